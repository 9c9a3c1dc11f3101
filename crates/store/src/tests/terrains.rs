//! Terrains: stored with their metadata and bytes, one row per kind and SHA-256, immutable.

use super::*;

fn new_terrain(kind: TerrainKind, bytes: &[u8]) -> NewTerrain {
    // Not the real SHA-256 of the bytes: the store keys on what it is given.
    let sha256 = format!("{:0>64}", bytes.len());
    NewTerrain {
        kind,
        sha256,
        width: 3,
        height: 2,
        resolution_m: 0.5,
        bounds: TerrainBounds {
            min_x: -1.0,
            min_y: -0.5,
            max_x: 0.5,
            max_y: 0.5,
        },
        bytes: bytes.to_vec(),
    }
}

#[tokio::test]
async fn terrains_are_stored_once_per_kind_and_hash() {
    let (_d, store) = fresh().await;
    terrains_on(store).await;
}

pub(super) async fn terrains_on(store: Store) {
    // Bytes with a NUL and every byte value: a BLOB, not text.
    let bytes: Vec<u8> = (0..=255u8).chain([0, 0, 7]).collect();
    let Created::New(t) = store
        .create_terrain(new_terrain(TerrainKind::Dem, &bytes))
        .await
        .unwrap()
    else {
        panic!("expected a new row")
    };
    assert_eq!(t.kind, TerrainKind::Dem);
    assert_eq!(t.byte_length, bytes.len() as u64);
    assert_eq!((t.width, t.height, t.resolution_m), (3, 2, 0.5));
    assert_eq!(t.bounds.min_x, -1.0);
    assert_eq!(store.get_terrain(t.id).await.unwrap(), t);
    assert_eq!(store.get_terrain_bytes(t.id).await.unwrap(), bytes);
    // The same bytes again: the stored row, nothing written.
    assert_eq!(
        store
            .create_terrain(new_terrain(TerrainKind::Dem, &bytes))
            .await
            .unwrap(),
        Created::Existing(t.clone())
    );
    // The same bytes as a hazard mask are another terrain.
    let h = store
        .create_terrain(new_terrain(TerrainKind::Hazards, &bytes))
        .await
        .unwrap();
    let Created::New(h) = h else {
        panic!("expected a new row: {h:?}")
    };
    assert_ne!(h.id, t.id);
    assert_eq!(
        store.get_terrain(h.id).await.unwrap().kind,
        TerrainKind::Hazards
    );
    // Unknown ids.
    for r in [
        store.get_terrain(TerrainId::new()).await.map(|_| ()),
        store.get_terrain_bytes(TerrainId::new()).await.map(|_| ()),
    ] {
        assert!(
            matches!(
                r,
                Err(StoreError::NotFound {
                    what: "terrain",
                    ..
                })
            ),
            "{r:?}"
        );
    }
    // The schema keeps terrains immutable and their kinds closed, whoever writes.
    let r = sqlx::query("UPDATE terrains SET width = 9 WHERE id = $1")
        .bind(t.id.to_string())
        .execute(&store.pool)
        .await;
    assert!(r.is_err(), "{r:?}");
    let mut other = new_terrain(TerrainKind::Dem, b"x");
    other.sha256 = "1".repeat(64);
    let r = sqlx::query(
        "INSERT INTO terrains (id, kind, created_at, sha256, byte_length, width, height,
             resolution_m, min_x, min_y, max_x, max_y, data)
         VALUES ('t', 'slope', 0, $1, 1, 1, 1, 1.0, 0.0, 0.0, 1.0, 1.0, $2)",
    )
    .bind(&other.sha256)
    .bind(other.bytes.clone())
    .execute(&store.pool)
    .await;
    assert!(r.is_err(), "{r:?}");
    assert_eq!(store.get_terrain(t.id).await.unwrap().width, 3);
}
