// The stages a session passes through, as the server names them (`GET /api/v1/stages`):
// read once per page, then looked up by id.

import { api } from './api.js';

let list = [];
let byId = new Map();
let loading = null;

/** Reads the stages (once; again after a failure). */
export function loadStages() {
  loading ??= api('GET', '/api/v1/stages').then(
    (stages) => {
      list = stages;
      byId = new Map(stages.map((st) => [st.id, st]));
    },
    (err) => {
      loading = null;
      throw err;
    },
  );
  return loading;
}

/** Every stage: the numbered ones in order, then the others (`number` null). */
export function stages() {
  return list;
}

/** A stage as people read it: `1. Operation planning`, `Accepted` (its id if unknown). */
export function stageName(id) {
  const st = byId.get(id);
  if (!st) return id;
  return st.number ? `${st.number}. ${st.label}` : st.label;
}
