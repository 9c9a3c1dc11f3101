//! Sets `cfg(hpom_pg)` when `HPOM_TEST_POSTGRES` is set, so that the PostgreSQL test suite
//! (`tests/api_postgres`) is built only where a PostgreSQL server is there to run it.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(hpom_pg)");
    println!("cargo::rerun-if-env-changed=HPOM_TEST_POSTGRES");
    if std::env::var_os("HPOM_TEST_POSTGRES").is_some_and(|v| !v.is_empty()) {
        println!("cargo::rustc-cfg=hpom_pg");
    }
}
