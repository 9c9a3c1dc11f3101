//! Any bytes through the readers of hpom's documents: the expression language (parse,
//! evaluate, print and read back), the library (parse and check) and the scenario (parse,
//! and check against the CE-4 library). A panic, a stack overflow, or a printed expression
//! that reads back differently, is a crash. Seeds: `fuzz/seeds/` (a
//! few expressions) and `tests/scenarios/ce4-yutu2/`; from `crates/hpom`, run
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run documents fuzz/corpus/documents fuzz/seeds ../../tests/scenarios/ce4-yutu2`.
#![no_main]

use hpom::expr::{Expr, Scope};
use hpom::value::Value;
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

struct Names;
impl Scope for Names {
    fn get(&self, name: &str) -> Option<Value> {
        match name.len() % 4 {
            0 => Some(Value::Float(name.len() as f64)),
            1 => Some(Value::Str(name.into())),
            2 => Some(Value::Bool(name.len().is_multiple_of(3))),
            _ => Some(Value::Int(i64::MIN)),
        }
    }
    fn call(&self, _name: &str, args: &[Value]) -> Option<Result<Value, String>> {
        Some(Ok(Value::Float(args.len() as f64)))
    }
}

fn ce4() -> &'static hpom::Compiled {
    static LIB: OnceLock<hpom::Compiled> = OnceLock::new();
    LIB.get_or_init(|| {
        let text = include_str!("../../../../tests/scenarios/ce4-yutu2/library.json");
        let lib = hpom::parse_library(text).expect("the CE-4 library reads");
        hpom::check_library(&lib, &hpom::Registry::builtin()).expect("the CE-4 library checks")
    })
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(e) = Expr::parse(&text) {
        let _ = e.eval(&Names);
        let _ = e.names();
        let printed = e.to_string();
        assert_eq!(Expr::parse(&printed).as_ref().ok(), Some(&e), "{printed}");
    }
    if let Ok(lib) = hpom::parse_library(&text) {
        let _ = hpom::check_library(&lib, &hpom::Registry::builtin());
    }
    if let Ok(sc) = hpom::parse_scenario(&text) {
        let _ = hpom::check_scenario(&sc, &ce4().library);
    }
});
