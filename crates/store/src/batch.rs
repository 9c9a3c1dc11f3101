//! The writes of one SQLite transaction sent together: one text of several statements, their
//! `$n` placeholders renumbered after those before them, the arguments bound in order.
//! On PostgreSQL a whole transition is one statement of data-modifying CTEs
//! (`sessions::postgres_transition`), whose arguments are these too.
//!
//! Design: docs/design/storage.md (one call per SQLite transaction)

use crate::Result;
use sqlx::{AnyConnection, Row};

/// An argument of a statement in a batch.
#[derive(Clone, Debug)]
pub(crate) enum Arg {
    /// Text, or NULL.
    Text(Option<String>),
    /// An integer, or NULL.
    Int(Option<i64>),
}

impl From<String> for Arg {
    fn from(s: String) -> Self {
        Arg::Text(Some(s))
    }
}

impl From<Option<String>> for Arg {
    fn from(s: Option<String>) -> Self {
        Arg::Text(s)
    }
}

impl From<i64> for Arg {
    fn from(i: i64) -> Self {
        Arg::Int(Some(i))
    }
}

impl From<Option<i64>> for Arg {
    fn from(i: Option<i64>) -> Self {
        Arg::Int(i)
    }
}

/// Statements to run in order in the caller's transaction.
#[derive(Debug, Default)]
pub(crate) struct Batch {
    writes: Vec<(&'static str, Vec<Arg>)>,
}

impl Batch {
    /// Adds a statement whose placeholders are `$1` to `$n`, `args` holding `n` values.
    pub(crate) fn push(&mut self, sql: &'static str, args: Vec<Arg>) {
        self.writes.push((sql, args));
    }

    /// Runs the statements in order on `conn` (SQLite) in one call; returns the first column
    /// of every row they return (`RETURNING` an integer), in order.
    pub(crate) async fn run(self, conn: &mut AnyConnection) -> Result<Vec<i64>> {
        let mut out = Vec::new();
        if self.writes.is_empty() {
            return Ok(out);
        }
        let mut script = String::new();
        let mut offset = 0;
        for (sql, args) in &self.writes {
            renumber(sql, offset, &mut script);
            script.push_str(";\n");
            offset += args.len();
        }
        let args = self.writes.into_iter().flat_map(|(_, a)| a);
        let rows = bind(sqlx::query(sqlx::AssertSqlSafe(script)), args)
            .fetch_all(&mut *conn)
            .await?;
        for row in rows {
            out.push(row.try_get::<i64, _>(0)?);
        }
        Ok(out)
    }
}

/// Binds `args` to `q` in order.
pub(crate) fn bind<'q>(
    mut q: sqlx::query::Query<'q, sqlx::Any, sqlx::any::AnyArguments>,
    args: impl IntoIterator<Item = Arg>,
) -> sqlx::query::Query<'q, sqlx::Any, sqlx::any::AnyArguments> {
    for a in args {
        q = match a {
            Arg::Text(t) => q.bind(t),
            Arg::Int(i) => q.bind(i),
        };
    }
    q
}

/// Appends `sql` to `out` with each placeholder `$n` written as `$(n + offset)`. The
/// statements batched here are the store's own and have no `$` outside placeholders.
fn renumber(sql: &str, offset: usize, out: &mut String) {
    let mut rest = sql;
    while let Some(k) = rest.find('$') {
        out.push_str(&rest[..=k]);
        rest = &rest[k + 1..];
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        match rest[..digits].parse::<usize>() {
            Ok(n) => out.push_str(&(n + offset).to_string()),
            Err(_) => out.push_str(&rest[..digits]),
        }
        rest = &rest[digits..];
    }
    out.push_str(rest);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_are_renumbered_after_the_statements_before() {
        let mut out = String::new();
        renumber("SELECT $1, $2 WHERE x = $1 AND y = $10", 3, &mut out);
        assert_eq!(out, "SELECT $4, $5 WHERE x = $4 AND y = $13");
        let mut out = String::new();
        renumber("UPDATE t SET a = 1", 7, &mut out);
        assert_eq!(out, "UPDATE t SET a = 1");
    }
}
