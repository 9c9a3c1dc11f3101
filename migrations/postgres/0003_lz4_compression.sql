-- The large text columns written on every transition (the machine state, the operator's view)
-- and once per iteration or run (plans, PDDL texts, results) are compressed with lz4 instead
-- of PostgreSQL's default pglz when stored out of line: pglz cost PostgreSQL about a third of
-- its CPU under the load benchmark (100 concurrent CE-4 sessions), lz4 a small part of that.
-- Values already stored stay as they are; new ones are written with lz4. A server built
-- without lz4 (or one before PostgreSQL 14, which has no per-column compression) keeps pglz:
-- the statements run dynamically so that their refusal is caught, and nothing else changes.
DO $$
DECLARE
    col record;
BEGIN
    FOR col IN
        SELECT * FROM (VALUES
            ('session_states', 'state'),
            ('sessions', 'summary'),
            ('iterations', 'coarse_plan'),
            ('iterations', 'domain_extended'),
            ('iterations', 'problem_extended'),
            ('iterations', 'domain_standard'),
            ('iterations', 'problem_standard'),
            ('iterations', 'planner_output'),
            ('iterations', 'fine_plan'),
            ('iterations', 'report'),
            ('planning_runs', 'domain'),
            ('planning_runs', 'problem'),
            ('planning_runs', 'result')
        ) AS c (tab, name)
    LOOP
        BEGIN
            EXECUTE format('ALTER TABLE %I ALTER COLUMN %I SET COMPRESSION lz4', col.tab, col.name);
        EXCEPTION WHEN OTHERS THEN
            RAISE NOTICE 'column %.% keeps its compression: %', col.tab, col.name, SQLERRM;
        END;
    END LOOP;
END
$$;
