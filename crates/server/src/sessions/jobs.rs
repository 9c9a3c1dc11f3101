//! The compiled jobs of sessions: a job's library and scenario, checked again when read
//! and kept (both are immutable once stored).

use crate::fault::ServiceError;
use serde_json::Value;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use store::{JobId, Store};

/// A library and scenario the core has checked, ready for transitions and stages.
pub struct Loaded {
    /// The compiled library.
    pub compiled: hpom::Compiled,
    /// The scenario.
    pub scenario: hpom::Scenario,
}

/// How many jobs' compiled libraries and scenarios [`JobCache`] keeps.
const JOB_CACHE_SIZE: usize = 256;

/// Compiled libraries and scenarios by job. Both are immutable once stored, so a job's
/// compilation is good for every transition of its sessions; without the cache each
/// transition parsed and checked the library again (about a seventh of a session's work).
#[derive(Default)]
pub struct JobCache {
    map: Mutex<Cached>,
    /// What the stored documents are read with ([`crate::Config::stored_document_limits`]).
    limits: hpom::check::Limits,
    /// What the stored terrains a scenario names are read with (at least their own size).
    terrain_limits: terrain::DecodeLimits,
}

/// The entries, and their keys oldest first.
#[derive(Default)]
struct Cached {
    map: HashMap<JobId, (Arc<Loaded>, Arc<store::Job>)>,
    order: std::collections::VecDeque<JobId>,
}

impl JobCache {
    /// An empty cache that reads documents within `limits` and the terrains their
    /// scenarios name within `terrain_limits` (or the terrains' own size).
    pub fn new(limits: hpom::check::Limits, terrain_limits: terrain::DecodeLimits) -> Self {
        JobCache {
            map: Mutex::default(),
            limits,
            terrain_limits,
        }
    }

    /// The compiled job, from the cache, or read (its library, and the stored terrains its
    /// scenario's map names, attached to the map) and compiled now and kept (the oldest
    /// entry goes when the cache is full).
    pub async fn get(&self, store: &Store, job: &store::Job) -> Result<Arc<Loaded>, ServiceError> {
        if let Some((l, _)) = self.cached(job.id) {
            return Ok(l);
        }
        let library = store.get_library(job.library).await?;
        let Loaded { compiled, scenario } = load_with(&library.body, &job.scenario, &self.limits)?;
        let (compiled, scenario) =
            crate::terrains::attach_stored(store, self.terrain_limits, compiled, scenario)
                .await
                .map_err(|e| match e {
                    ServiceError::Store(e) => ServiceError::Store(e),
                    other => ServiceError::Internal(format!(
                        "a stored job's terrain does not load: {other}"
                    )),
                })?;
        let loaded = Arc::new(Loaded { compiled, scenario });
        if let Ok(mut m) = self.map.lock() {
            let c = &mut *m;
            let entry = (loaded.clone(), Arc::new(job.clone()));
            if c.map.insert(job.id, entry).is_none() {
                c.order.push_back(job.id);
            }
            while c.order.len() > JOB_CACHE_SIZE {
                if let Some(old) = c.order.pop_front() {
                    c.map.remove(&old);
                }
            }
        }
        Ok(loaded)
    }

    /// The compiled job and the job itself by id: from the cache without reading the job
    /// (jobs are immutable too), or as [`JobCache::get`].
    pub async fn by_id(
        &self,
        store: &Store,
        id: JobId,
    ) -> Result<(Arc<Loaded>, Arc<store::Job>), ServiceError> {
        if let Some(hit) = self.cached(id) {
            return Ok(hit);
        }
        let job = Arc::new(store.get_job(id).await?);
        Ok((self.get(store, &job).await?, job))
    }

    fn cached(&self, id: JobId) -> Option<(Arc<Loaded>, Arc<store::Job>)> {
        self.map.lock().ok()?.map.get(&id).cloned()
    }
}

/// Checks a stored library and scenario again (they were checked when stored), within the
/// default limits. The rasters the scenario's map names are not read ([`JobCache::get`]
/// attaches them).
pub fn load(library: &Value, scenario: &Value) -> Result<Loaded, ServiceError> {
    load_with(library, scenario, &hpom::check::Limits::DEFAULT)
}

/// Checks a stored library and scenario again within `limits`.
pub fn load_with(
    library: &Value,
    scenario: &Value,
    limits: &hpom::check::Limits,
) -> Result<Loaded, ServiceError> {
    let (compiled, scenario) = hpom::load_with(
        &library.to_string(),
        &scenario.to_string(),
        &hpom::Registry::builtin(),
        limits,
    )
    .map_err(|e| ServiceError::Internal(format!("a stored job does not load: {e}")))?;
    Ok(Loaded { compiled, scenario })
}

/// The job's scenario with the session's operations as they are now.
pub(super) fn with_operations(
    scenario: &hpom::Scenario,
    machine: &hpom::Session,
) -> hpom::Scenario {
    let mut scenario = scenario.clone();
    scenario.operations = machine
        .operations
        .operations
        .iter()
        .map(|op| hpom::scenario::PlannedOperation {
            operation: op.operation.clone(),
            option: Some(op.option.clone()),
            params: op.params.clone(),
        })
        .collect();
    scenario
}
