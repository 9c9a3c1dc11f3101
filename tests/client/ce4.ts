// The CE-4 walk's requests typed with what openapi-typescript generates from the served
// OpenAPI document (imported as `hpom-api`; crates/server/tests/api/generated_client.rs
// generates it and runs `tsc --strict` on this file). Each `@ts-expect-error` line is a
// request the types must refuse: were a type `any` or `unknown`, tsc would report the unused
// directive and the test would fail.
import type { components, paths } from "hpom-api";

type Schemas = components["schemas"];
type Json<T> = T extends { content: { "application/json": infer B } } ? B : never;

type Library = Json<paths["/api/v1/libraries"]["post"]["requestBody"]>;
type NewJob = Json<paths["/api/v1/jobs"]["post"]["requestBody"]>;
type ActionBody = Json<paths["/api/v1/sessions/{id}/actions"]["post"]["requestBody"]>;
type Session = Json<paths["/api/v1/sessions/{id}"]["get"]["responses"][200]>;
type Commands = Json<paths["/api/v1/sessions/{id}/commands"]["get"]["responses"][200]>;

// The library as tests/scenarios/ce4-yutu2/library.json has it, in part.
export function libraryName(library: Library): string {
  return library.name;
}

// A job of the CE-4 scenario.
export function job(scenario: Schemas["hpom.Scenario"]): NewJob {
  return {
    library: { name: "yutu2", version: "1" },
    name: "ce4",
    scenario,
    limits: { timeout_seconds: 60, first_only: true },
  };
}

// The walk's actions, at the revision the operator saw.
export function walk(session: Session): ActionBody[] {
  const events: Schemas["Action"][] = [
    { type: "choose_option", operation: 0, option: "default" },
    { type: "proceed" },
    { type: "set_branch", behavior: "b02", name: "trial_shots", value: 1 },
    { type: "set_parameter", operation: 1, name: "to", value: [{ x: 1.5, y: -2 }, [3, "S2"]] },
    { type: "proceed" },
    { type: "revise", to: "operation_planning" },
    { type: "accept" },
  ];
  return events.map((event) => ({ revision: session.revision, event }));
}

// What the accepted sequence says of itself.
export function summary(c: Commands): string {
  return `${c.commands.length} commands, sha256 ${c.sha256}, signed ${c.signed}`;
}

export const refused: unknown[] = [
  // @ts-expect-error: no such action
  { type: "launch" } satisfies Schemas["Action"],
  // @ts-expect-error: choose_option needs its option
  { type: "choose_option", operation: 0 } satisfies Schemas["Action"],
  // @ts-expect-error: a revision goes back to stage 1 or 2 only
  { type: "revise", to: "accepted" } satisfies Schemas["Action"],
  // @ts-expect-error: a value is never null
  null satisfies Schemas["hpom.Value"],
  // @ts-expect-error: an action body needs the revision
  { event: { type: "accept" } } satisfies ActionBody,
];
