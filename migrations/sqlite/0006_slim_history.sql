-- The machine state stores its iteration history once: each record of `state.history` whose
-- coarse plan, PDDL files, fine plan and report are the artifacts of its row in `iterations`
-- becomes a slim record that points to that row (the server rehydrates it when the whole
-- state is read; see `server::persist`):
--
--   {"iteration": n, "infeasibility": ...,
--    "artifacts": {"problem_actions": <the PDDL action map> | null, "fine": bool, "report": bool}}
--
-- A record is made slim only if its row holds exactly what it holds (the JSON artifacts
-- compared as minified text, the PDDL texts as text); any other record (no row, different
-- artifacts, an unexpected shape) is left whole, and the server reads whole records as they
-- are, so no stored session loses anything. The order of the records is kept (ORDER BY the
-- array index). States without a history array are not touched.
UPDATE sessions
SET state = json_set(state, '$.history', json((
    SELECT json_group_array(json(
        CASE WHEN json_type(h.value, '$.coarse') IS NOT NULL
                  AND (h.value ->> '$.iteration') = h.key + 1
                  AND i.coarse_plan IS NOT NULL
                  AND json(i.coarse_plan) = (h.value -> '$.coarse')
                  AND CASE json_type(h.value, '$.problem')
                          WHEN 'null' THEN 1
                          WHEN 'object' THEN
                              json_type(h.value, '$.problem.actions') = 'object'
                              AND i.domain_standard = (h.value ->> '$.problem.standard_domain')
                              AND i.problem_standard = (h.value ->> '$.problem.standard_problem')
                              AND i.domain_extended = (h.value ->> '$.problem.extended_domain')
                              AND i.problem_extended = (h.value ->> '$.problem.extended_problem')
                          ELSE 0 END
                  AND CASE json_type(h.value, '$.fine')
                          WHEN 'null' THEN 1
                          WHEN 'object' THEN json(i.fine_plan) = (h.value -> '$.fine')
                          ELSE 0 END
                  AND CASE json_type(h.value, '$.report')
                          WHEN 'null' THEN 1
                          WHEN 'object' THEN json(i.report) = (h.value -> '$.report')
                          ELSE 0 END
                  AND json_type(h.value, '$.infeasibility') IS NOT NULL
             THEN json_object(
                 'iteration', h.value ->> '$.iteration',
                 'infeasibility', json(h.value -> '$.infeasibility'),
                 'artifacts', json_object(
                     'problem_actions', CASE json_type(h.value, '$.problem')
                                            WHEN 'object' THEN json(h.value -> '$.problem.actions')
                                        END,
                     'fine', json(CASE json_type(h.value, '$.fine')
                                      WHEN 'object' THEN 'true' ELSE 'false' END),
                     'report', json(CASE json_type(h.value, '$.report')
                                        WHEN 'object' THEN 'true' ELSE 'false' END)))
             ELSE h.value END) ORDER BY h.key)
    FROM json_each(sessions.state, '$.history') AS h
    LEFT JOIN iterations AS i ON i.session_id = sessions.id AND i.number = h.key + 1
)))
WHERE json_type(state, '$.history') = 'array' AND json_array_length(state, '$.history') > 0;
