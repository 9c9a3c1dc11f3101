// Browser test of the hpom operator console: drives Debian's Chromium through playwright-core
// and, by clicking in the console only, walks the CE-4 (Yutu-2) session of SPEC §5.
//
// Usage: node tests/console/e2e.mjs BASE_URL      (a running `hpom serve` without API keys)
// Env:   CHROMIUM (default /usr/bin/chromium); HPOM_CONSOLE_SCREENSHOT=PATH to save a picture
//        of the accepted CE-4 session; HPOM_CONSOLE_OUT=DIR for the screenshots of part 6;
//        HPOM_CONSOLE_WALKS=ce4,revision,polling,timeline,terrain to run only some parts (in that order).
// Exit 0 when every check holds; 1 otherwise, with a screenshot in the temp dir (its path is
// printed). Run by `cargo test -p server --test api console`.
//
// 1. Libraries: a broken library shows the server's 422 with its JSON pointer; the CE-4
//    library is stored from its file.
// 2. Jobs: the CE-4 job from its scenario file, time limit 60 s, first plan only.
// 3. Session: stage 1 choose an option; a concurrent change makes the next action stale (409
//    shown, view refreshed); proceed; stage 2 review the behaviors; proceed; stages 3-7 run; the
//    consistency report; accepted; fine plan, artifacts, command table, commands.csv; the
//    sequence shown unsigned with the SHA-256 of the downloaded bytes, signed off for uplink;
//    the uplink packages per window, as many as the API serves;
//    telemetry within tolerance from another client shown, the sign-off standing.
// 4. With an API key in the tab, an iteration limit of 1: the report is inconsistent and the
//    session waits for revision; reorder at stage 2, revise, accept; events over fetch.
// 5. Without the event stream the view polls; cancel a session.
// 6. The plan in time: an accepted CE-4 session opened by its URL /sessions/{id} (and by an old
//    /#session= link, and after a reload) shows a timeline bar per behavior with the inserted charges, the
//    2 communication windows, the energy plot with its floor and the consistency report; a
//    finding highlights its behavior; hover and keyboard focus show a behavior's facts;
//    keyboard zoom and pan change the visible range; Enter shows the virtual instructions.
//    The late-charge session (several iterations) shows the diff of its last two iterations.
//    The timeline component draws 1,000 behaviors in under 200 ms (performance.now() in the
//    page). Full-page screenshots of these views go to HPOM_CONSOLE_OUT (default: a folder in
//    the temp dir), each path printed.
// 7. Terrain: the CE-4 day over its DEM and hazard mask (tests/scenarios/ce4-terrain/),
//    uploaded with POST /api/v1/terrains: the site map draws the hillshade and the hazards in
//    the browser, a path per move, and the rover where a hovered behavior leaves it (the
//    CE-4 walk of part 3 checks the map without a DEM).

import { chromium } from 'playwright-core';
import { createHash } from 'node:crypto';
import { mkdir, readFile, writeFile } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const base = (process.argv[2] ?? '').replace(/\/$/, '');
if (!base) {
  console.error('usage: node tests/console/e2e.mjs BASE_URL');
  process.exit(2);
}
const here = path.dirname(fileURLToPath(import.meta.url));
const data = path.join(here, '..', 'scenarios', 'ce4-yutu2');
const LIBRARY = path.join(data, 'library.json');
const SCENARIO = path.join(data, 'scenario.json');
const LATE_CHARGE = path.join(data, 'late-charge.json');
const TERRAIN_DIR = path.join(here, '..', 'scenarios', 'ce4-terrain');
const TERRAIN = path.join(TERRAIN_DIR, 'scenario.json');
const OUT = process.env.HPOM_CONSOLE_OUT || path.join(tmpdir(), 'hpom-console-e2e');
const KEY = 'console-e2e-key-0123456789';
const ISO_MS = /^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z$/;
const STAGE_WAIT = 180_000;

const t0 = Date.now();
const log = (...a) => console.log(`[${((Date.now() - t0) / 1000).toFixed(1)} s]`, ...a);

function check(ok, what) {
  if (!ok) throw new Error(`check failed: ${what}`);
  log(`ok: ${what}`);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: [
    '--headless',
    '--no-sandbox',
    '--disable-gpu',
    '--disable-quic',
    '--no-first-run',
    '--disable-background-networking',
    '--disable-component-update',
    '--disable-sync',
  ],
});
const context = await browser.newContext({ viewport: { width: 1400, height: 1000 }, acceptDownloads: true });
context.setDefaultTimeout(30_000);
const page = await context.newPage();
const pageErrors = [];
page.on('pageerror', (e) => pageErrors.push(e));
page.on('dialog', (d) => d.accept());

/** Waits until the text of `selector` contains `text`. */
async function waitText(selector, text, timeout = 30_000) {
  try {
    await page.waitForFunction(
      ([s, t]) => document.querySelector(s)?.textContent.includes(t),
      [selector, text],
      { timeout },
    );
  } catch (e) {
    const now = await page.locator(selector).first().textContent().catch(() => '(absent)');
    throw new Error(`waited for ${selector} to contain ${JSON.stringify(text)}; it shows ${JSON.stringify(now)}`);
  }
}

const revision = async () => Number(await page.locator('#session-revision').textContent());
const sessionId = async () => (await page.locator('.session-id code').textContent()).trim();

/** Reads a file into the form by its file input, and waits until the textarea has it. */
async function upload(fileInput, textarea, file) {
  await page.locator(fileInput).setInputFiles(file);
  await page.waitForFunction((t) => document.querySelector(t).value.length > 100, textarea);
}

async function createJob(name, iterationLimit) {
  await page.locator('#job-library').selectOption({ label: 'yutu2 1' });
  await page.locator('#job-name').fill(name);
  await upload('#job-file', '#job-scenario', SCENARIO);
  await page.locator('#job-timeout').fill('60');
  await page.locator('#job-first').check();
  await page.locator('#job-iterations').fill(iterationLimit ? String(iterationLimit) : '');
  await page.getByRole('button', { name: 'Create job' }).click();
  await waitText('#job-result', 'Created job');
  await page.locator('#job-table tbody tr', { hasText: name }).first().waitFor();
}

async function startSession(jobName) {
  const row = page.locator('#job-table tbody tr', { hasText: jobName }).first();
  await row.getByRole('button', { name: 'Start session' }).click();
  await waitText('#session-stage', '1. Operation planning');
  await page.getByRole('button', { name: 'Proceed to stage 2: coarse behavior sequence' }).waitFor();
}

async function proceedToBehaviors() {
  await page.getByRole('button', { name: 'Proceed to stage 2: coarse behavior sequence' }).click();
  await waitText('#session-stage', '2. Coarse behavior sequence');
  await page.getByRole('button', { name: /^Proceed to stages 3–7/ }).waitFor({ timeout: STAGE_WAIT });
}

async function runStages(until) {
  await page.getByRole('button', { name: /^Proceed to stages 3–7/ }).click();
  await waitText('#session-stage', until, STAGE_WAIT);
}

async function walkCe4() {
  await page.goto(base + '/');
  check((await page.title()).includes('hpom'), 'the console loads at /');

  // 1. Libraries: the server's 422 with the JSON pointer next to the input.
  const broken = JSON.parse(await readFile(LIBRARY, 'utf8'));
  broken.name = 'broken';
  broken.rover.energy_floor = 'low';
  await page.locator('#library-json').fill(JSON.stringify(broken));
  await page.getByRole('button', { name: 'Store library' }).click();
  await waitText('#library-errors', 'invalid_library');
  await waitText('#library-errors', '/rover/energy_floor');
  log('ok: a broken library shows invalid_library and the pointer /rover/energy_floor');
  await upload('#library-file', '#library-json', LIBRARY);
  await page.getByRole('button', { name: 'Store library' }).click();
  await waitText('#library-result', 'Stored yutu2 1');
  check((await page.locator('#library-errors').textContent()) === '', 'the error box is cleared');
  await page.locator('#library-table tbody tr', { hasText: 'yutu2' }).waitFor();
  log('ok: the CE-4 library is stored from its file and listed');

  // 2. Jobs.
  await createJob('ce4');
  log('ok: the CE-4 job is created from its scenario file and listed');

  // 3. Session, stage 1.
  await startSession('ce4');
  const id = await sessionId();
  log(`session ${id}`);
  check((await page.locator('table.operations tbody tr').count()) === 11, 'stage 1 shows the 11 operations');
  check((await revision()) === 0, 'a new session is at revision 0');
  await page.getByLabel('Option of operation 2').selectOption('high_rate_trial');
  await page.getByRole('button', { name: 'Choose option for operation 2' }).click();
  await waitText('#session-revision', '1');
  check(
    (await page.getByLabel('Option of operation 2').inputValue()) === 'high_rate_trial',
    'operation 2 (perception at S1) takes the option high_rate_trial',
  );

  // A concurrent change: another operator acts while our request is on its way.
  const seen = await revision();
  await page.route('**/api/v1/sessions/*/actions', async (route) => {
    const other = await fetch(`${base}/api/v1/sessions/${id}/actions`, {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ revision: seen, event: { type: 'choose_option', operation: 7, option: 'quick' } }),
    });
    if (other.status !== 200) throw new Error(`the other operator's action failed: ${other.status}`);
    await route.continue();
  });
  await page.getByLabel('Option of operation 4').selectOption('full_panorama');
  await page.getByRole('button', { name: 'Choose option for operation 4' }).click();
  await waitText('.action-error', 'stale_revision');
  await waitText('.action-error', 'Nothing was applied');
  await waitText('#session-revision', String(seen + 1));
  await page.unroute('**/api/v1/sessions/*/actions');
  check(
    (await page.getByLabel('Option of operation 4').inputValue()) === 'standard',
    'a stale revision shows 409 stale_revision, applies nothing, and refreshes the view',
  );

  // Compare every option beside stage 1, then pick a row: choose_option at the shown revision.
  const before = await revision();
  await page.getByRole('button', { name: 'Compare options' }).click();
  const compare = page.getByTestId('compare-table');
  await compare.waitFor({ timeout: STAGE_WAIT });
  const crow = compare.locator('tbody tr');
  check((await crow.count()) === 18, 'the comparison has a row per (operation, option): 4 perceptions × 4 + 2');
  const full8 = await compare.locator('tbody tr[data-operation="8"][data-option="full_panorama"]').textContent();
  check(full8.includes('awaiting_revision') && full8.includes('window 0'), 'full_panorama at the target does not fit window 0, and says why');
  check((await compare.locator('tbody tr.best').count()) === 5, 'each compared operation has its best accepted row');
  await page.getByRole('button', { name: 'Choose option spectra_only for operation 11' }).click();
  await waitText('#session-revision', String(before + 1));
  check((await page.getByLabel('Option of operation 11').inputValue()) === 'spectra_only', 'choosing a row of the comparison sets that option');
  await page.getByLabel('Option of operation 11').selectOption('standard');
  await page.getByRole('button', { name: 'Choose option for operation 11' }).click();
  await waitText('#session-revision', String(before + 2));
  log('ok: compare options shows 18 rows, the best per operation, and a row is chosen with choose_option');

  // Stage 2: the coarse behavior sequence.
  await proceedToBehaviors();
  check((await page.locator('.action-error').textContent()) === '', 'the next action clears the error');
  const behaviors = page.locator('table.behaviors tbody tr');
  const n = await behaviors.count();
  check(n >= 12, `stage 2 shows the expanded behaviors (${n}, with the downlink of high_rate_trial)`);
  check((await behaviors.first().textContent()).includes('enter_ttc'), 'the sequence starts by entering the TT&C zone');
  check((await behaviors.last().textContent()).includes('explore'), 'the sequence ends with the exploration');

  // Stages 3-7 run by themselves; the report is consistent and the session accepted.
  await runStages('Accepted');
  check((await page.locator('#session-status').textContent()) === 'finished', 'the session is accepted and finished');
  await waitText('#report-verdict', 'Consistent');
  const iterations = await page.locator('.iter-list button').count();
  check(iterations >= 2, `the iterations are listed (${iterations}): the first was fed back`);
  for (let i = 1; i <= iterations; i++) {
    await page.getByRole('button', { name: `Iteration ${i}`, exact: true }).click();
    await waitText('#iteration-h', `Iteration ${i}`);
    await page.locator('#report-verdict').waitFor();
    const verdict = await page.locator('#report-verdict').textContent();
    if (verdict.startsWith('Inconsistent')) {
      check((await page.locator('table.report-items tr.inconsistent').count()) > 0, `iteration ${i}: the inconsistencies are highlighted`);
      check((await page.locator('table.fine-plan tr.inconsistent').count()) > 0, `iteration ${i}: so are their behaviors in the fine plan`);
    }
  }
  await page.getByRole('button', { name: `Iteration ${iterations}`, exact: true }).click();
  await waitText('#iteration-h', `Iteration ${iterations}`);

  // The site map: the waypoints, the rover's start, one path per move of the accepted plan;
  // the CE-4 scenario has graph waypoints and no DEM, so no hillshade.
  await checkMap(id, { dem: false });

  // The fine plan, like Table 1.
  const fine = page.locator('table.fine-plan tbody tr');
  check((await fine.count()) >= 12, 'the fine plan has a row per behavior');
  const first = await fine.first().locator('td').allTextContents();
  check(first[1].includes('enter_ttc') && first[2] === '2019-12-23T22:31:50.000Z', `fine plan row 1 enters TT&C at the window start (${first.slice(1, 4)})`);
  check(ISO_MS.test(first[3]), 'fine plan times are ISO 8601 UTC with milliseconds');

  // Artifacts: PDDL in both forms.
  await page.getByRole('link', { name: 'domain.pddl', exact: true }).click();
  await waitText('.viewer pre', '(define (domain');
  await page.getByRole('link', { name: 'domain.extended.pddl', exact: true }).click();
  await waitText('.viewer pre', ':processes');
  await page.getByRole('link', { name: 'problem.pddl', exact: true }).click();
  await waitText('.viewer pre', '(define (problem');
  log('ok: the domain and problem PDDL open in both forms');

  // The accepted command sequence.
  const api = await (await fetch(`${base}/api/v1/sessions/${id}/commands`)).json();
  const rows = page.locator('table.command-table tbody tr');
  await rows.first().waitFor();
  const count = await rows.count();
  check(count === api.commands.length && count > 20, `the command table has every command (${count})`);
  const cells = await Promise.all([...Array(count).keys()].map((i) => rows.nth(i).locator('td').allTextContents()));
  // The relay link steps of entering TT&C are ground-only: the first rover command is b02's mast pointing.
  check(
    cells[0][3].includes('b02') && cells[0][4] === 'mast_pointing' && cells[0][1] === '2019-12-23T22:37:00.001Z' && cells[0][6] === 'YT2_MAST_POINT',
    `the first command is b02's mast pointing (YT2_MAST_POINT) at 2019-12-23T22:37:00.001Z (${cells[0].slice(0, 7)})`,
  );
  check(cells.slice(-10).some((c) => c[3].includes('explore')), 'an explore command is near the end');
  check(cells.every((c) => ISO_MS.test(c[1]) && ISO_MS.test(c[2])), 'every command time is ISO 8601 UTC with milliseconds');
  check(cells.every((c, i) => i === 0 || c[1] >= cells[i - 1][1]), 'the commands are in time order');
  const [download] = await Promise.all([page.waitForEvent('download'), page.getByRole('link', { name: 'Download commands.csv' }).click()]);
  const csv = await readFile(await download.path(), 'utf8');
  check(
    csv.startsWith('seq,start,end,behavior_id,name,params,stem,bytes,package,window\n') && csv.trim().split('\n').length === count + 1,
    `commands.csv downloads with a header and ${count} rows`,
  );
  // The uplink packages, per window, as many as the server has.
  const uplink = await (await fetch(`${base}/api/v1/sessions/${id}/uplink`)).json();
  const packages = page.locator('[data-testid="uplink"] [data-testid="uplink-package"]');
  await packages.first().waitFor();
  const shownPackages = await packages.count();
  check(shownPackages === uplink.packages.length && shownPackages > 0, `the uplink view shows every package (${shownPackages})`);
  const firstPackage = await packages.first().textContent();
  check(
    firstPackage.includes(uplink.packages[0].uplink_start) && firstPackage.includes(`${uplink.packages[0].bytes} bytes`) && firstPackage.includes('YT2_MAST_POINT'),
    `package 1 shows its send time, size and stems (${firstPackage.slice(0, 90)}…)`,
  );
  const meters = page.locator('[data-testid="uplink"] meter');
  check((await meters.count()) === uplink.windows.length, `a bar of bytes used against capacity per window (${uplink.windows.length})`);
  check((await page.locator('#signoff-uplink-sha256').textContent()).trim() === uplink.uplink_sha256, 'the sign-off box shows the uplink hash');
  // Sign-off for uplink: shown unsigned with the hash of the bytes served, then signed.
  const box = page.locator('#signoff');
  check((await box.getAttribute('class')).includes('unsigned'), 'the accepted sequence is shown not signed off');
  check((await box.textContent()).includes('Not signed off for uplink'), 'the sign-off state says so');
  const shown = (await page.locator('#plan-sha256').textContent()).trim();
  const digest = createHash('sha256').update(csv, 'utf8').digest('hex');
  check(shown === digest && shown === api.sha256, `the shown SHA-256 is the hash of the downloaded commands.csv (${shown.slice(0, 12)}…)`);
  await page.getByLabel('Flight director').fill('FD e2e');
  await page.getByRole('button', { name: 'Sign off for uplink' }).click();
  await page.locator('#signoff.signed').waitFor();
  await waitText('#signoff', 'Signed off for uplink by FD e2e');
  const signed = await (await fetch(`${base}/api/v1/sessions/${id}/commands`)).json();
  check(signed.signed === true && signed.signed_by === 'FD e2e' && signed.sha256 === digest, 'the server has the sign-off of exactly these bytes');
  check((await page.getByRole('button', { name: 'Sign off for uplink' }).count()) === 0, 'a signed sequence offers no second sign-off');
  // Telemetry from another client (the ground system), within tolerance: the console picks it
  // up, shows the reconciliation, and the plan and its sign-off stand.
  const now = await (await fetch(`${base}/api/v1/sessions/${id}`)).json();
  const tl = await (await fetch(`${base}/api/v1/sessions/${id}/iterations/${now.iteration}/timeline`)).json();
  // Everything up to the perception at S2 done, the rover there with about the planned charge.
  const upTo = tl.behaviors.findIndex((b) => b.behavior === 'perceive' && b.params.site === 'S2');
  const done = tl.behaviors.slice(0, upTo + 1);
  const last = done[done.length - 1];
  const posted = await fetch(`${base}/api/v1/sessions/${id}/telemetry`, {
    method: 'POST',
    headers: { 'content-type': 'application/json' },
    body: JSON.stringify({ revision: now.revision, at: last.end, completed: done.map((b) => b.id), energy: last.energy_end - 1, position: 'S2' }),
  });
  check(posted.status === 202, `telemetry within tolerance is taken (${posted.status}: ${posted.status === 202 ? '' : await posted.text()})`);
  await waitText('#reconciliation', 'within tolerance, the plan stands');
  check((await page.locator('#reconciliation tr.beyond').count()) === 0, 'no finding is beyond tolerance');
  await waitText('#signoff', 'Signed off for uplink by FD e2e');
  log('ok: the reconciliation is shown and the sign-off still holds');
  await mkdir(OUT, { recursive: true });
  // Pictures for people, not checks: a redraw under the camera (the view polls) skips one.
  for (const [what, sel] of [['signoff', '#signoff'], ['reconciliation', '#reconciliation']]) {
    const shot = path.join(OUT, `${what}.png`);
    try {
      await page.locator(sel).screenshot({ path: shot, timeout: 5000 });
      log(`screenshot of the ${what}: ${shot}`);
    } catch (e) {
      log(`no screenshot of the ${what}: ${e.message.split('\n')[0]}`);
    }
  }
  // The server's list of the job's sessions shows this one, accepted.
  await page.locator('#job-table tbody tr', { hasText: 'ce4' }).first().getByRole('button', { name: 'Sessions' }).click();
  await waitText('#job-sessions', 'accepted (finished)');
  log("ok: the job's sessions are listed by the server, this one accepted");
  // The Sessions page: every session and what it waits for, filtered by the server.
  await page.locator('#sessions-waiting').selectOption('finished');
  await page.locator(`#sessions-table tr[data-session="${id}"]`).waitFor();
  check((await page.locator(`#sessions-table tr[data-session="${id}"]`).textContent()).includes('nothing (finished)'), 'the Sessions page says the accepted session waits for nothing');
  await page.locator('#sessions-waiting').selectOption('operator');
  await page.locator(`#sessions-table tr[data-session="${id}"]`).waitFor({ state: 'detached' });
  log('ok: the Sessions page lists the session among the finished, not among those waiting for an operator');
  // A session's own URL shows the session first.
  await page.goto(`${base}/sessions/${id}`);
  await page.locator('#main.session-first').waitFor();
  await waitText('#session-stage', 'Accepted');
  log('ok: /sessions/{id} shows the session first');
  // Back to the start page, so that nothing of this session's view is still loading when
  // the next part starts counting requests.
  await page.goto(base + '/');
  await page.locator('#library-table tbody tr', { hasText: 'yutu2' }).waitFor();
  check(pageErrors.length === 0, 'no script errors');
  if (process.env.HPOM_CONSOLE_SCREENSHOT) {
    await page.locator('#session').scrollIntoViewIfNeeded();
    await page.screenshot({ path: process.env.HPOM_CONSOLE_SCREENSHOT, fullPage: true });
    log(`screenshot of the accepted session: ${process.env.HPOM_CONSOLE_SCREENSHOT}`);
  }
}

async function walkRevision() {
  // An API key for this tab: every API request carries it (a server without keys ignores it).
  const unkeyed = [];
  page.on('request', (r) => {
    if (r.url().includes('/api/v1/') && r.headers().authorization !== `Bearer ${KEY}`) unkeyed.push(r.url());
  });
  await page.locator('#api-key').fill(KEY);
  await page.getByRole('button', { name: 'Use key' }).click();
  await waitText('#key-state', 'a key is set');

  await createJob('ce4-one-iteration', 1);
  await startSession('ce4-one-iteration');
  await proceedToBehaviors();
  await waitText('.live', 'live (server-sent events)');
  log('ok: with a key, events come over fetch and the view is live');
  const shots = page.getByRole('textbox', { name: 'Branch point trial_shots of b02' });
  if (await shots.count()) {
    const rev = await revision();
    await shots.fill('2');
    await page.getByRole('button', { name: 'Set branch point trial_shots of b02' }).click();
    await waitText('#session-revision', String(rev + 1));
    check((await shots.inputValue()) === '2', 'stage 2: the branch point trial_shots of b02 is set to 2');
  } else {
    log('skipped: the server offers no set_branch at stage 2');
  }
  const before = await revision();
  await page.getByRole('button', { name: 'Move b03 down' }).click();
  await waitText('#session-revision', String(before + 1));
  check((await page.locator('table.behaviors tbody tr').nth(3).getAttribute('data-behavior')) === 'b03', 'reorder moves b03 down');
  await page.getByRole('button', { name: 'Move b03 up' }).click();
  await waitText('#session-revision', String(before + 2));
  check((await page.locator('table.behaviors tbody tr').nth(2).getAttribute('data-behavior')) === 'b03', 'and back up');

  // One iteration only: the inconsistent report sends the session to the operator.
  await runStages('Awaiting revision');
  await waitText('fieldset.panel', 'not consistent');
  await waitText('#report-verdict', 'Inconsistent');
  check((await page.locator('table.report-items tr.inconsistent').count()) > 0, 'the inconsistent report is highlighted');
  check((await page.locator('table.fine-plan tr.inconsistent').count()) > 0, 'and the behaviors it names in the fine plan');

  await page.getByRole('button', { name: 'Revise from stage 2 (behaviors)' }).click();
  await waitText('#session-stage', '2. Coarse behavior sequence');
  log('ok: revise goes back to stage 2');
  await runStages('Awaiting revision');
  await waitText('#session-iteration', '2');
  await page.getByRole('button', { name: 'Accept the fine plan' }).click();
  await waitText('#session-stage', 'Accepted');
  await page.locator('table.command-table tbody tr').first().waitFor();
  log('ok: the operator accepts the fine plan; the command table is shown');
  check((await page.locator('.iter-list button').count()) === 2, 'both iterations are listed');
  check(unkeyed.length === 0, `every API request carried the key (${unkeyed.slice(0, 3)})`);
  await page.getByRole('button', { name: 'Forget key' }).click();
  await waitText('#key-state', 'no key');
}

async function walkPollingAndCancel() {
  // The event stream refused (as by a proxy): the view polls, and sees another operator's change.
  await page.route('**/api/v1/sessions/*/events', (route) =>
    route.fulfill({ status: 503, contentType: 'application/json', body: '{"code":"unavailable","message":"test","details":null}' }),
  );
  await startSession('ce4-one-iteration');
  await waitText('.live', 'polling every 2 s');
  const id = await sessionId();
  const other = await fetch(`${base}/api/v1/sessions/${id}/actions`, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ revision: 0, event: { type: 'proceed' } }),
  });
  check(other.status === 200, 'another operator proceeds');
  await waitText('#session-stage', '2. Coarse behavior sequence', 15_000);
  log('ok: without the event stream, polling shows the change');
  await page.unroute('**/api/v1/sessions/*/events');
  await page.getByRole('button', { name: 'Cancel session' }).click();
  await waitText('#session-stage', 'Cancelled');
  check((await page.locator('#session-status').textContent()) === 'finished', 'a cancelled session is finished');
}

// --- 6. The plan in time --------------------------------------------------------------------

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function call(method, p, body) {
  const res = await fetch(base + p, {
    method,
    headers: body === undefined ? {} : { 'Content-Type': 'application/json' },
    body: body === undefined ? undefined : typeof body === 'string' ? body : JSON.stringify(body),
  });
  const text = await res.text();
  if (res.status >= 400) throw new Error(`${method} ${p}: HTTP ${res.status}: ${text.slice(0, 300)}`);
  return text ? JSON.parse(text) : null;
}

/** A session of `scenarioFile` made and driven through the API with the defaults (proceed, accept). */
async function apiSession(scenarioFile, name) {
  await call('POST', '/api/v1/libraries?version=1', await readFile(LIBRARY, 'utf8'));
  const scenario = JSON.parse(await readFile(scenarioFile, 'utf8'));
  const job = await call('POST', '/api/v1/jobs', {
    library: { name: 'yutu2', version: '1' },
    name,
    scenario,
    limits: { timeout_seconds: 60, first_only: true },
  });
  let s = await call('POST', `/api/v1/jobs/${job.id}/sessions`, {});
  const start = Date.now();
  while (s.status !== 'finished') {
    if (Date.now() - start > STAGE_WAIT) throw new Error(`session ${s.id} of ${name} not finished: ${s.stage}`);
    if (s.status === 'running') await sleep(100);
    else {
      const event = s.stage === 'awaiting_revision' ? { type: 'accept' } : { type: 'proceed' };
      await call('POST', `/api/v1/sessions/${s.id}/actions`, { revision: s.revision, event });
    }
    s = await call('GET', `/api/v1/sessions/${s.id}`);
  }
  return s;
}

const count = (testid) => page.locator(`[data-testid="${testid}"]`).count();

/** Whether a timeline behavior is a move: its own `path`, or an instruction's `path` parameter. */
const isMove = (b) => (Array.isArray(b.path) && b.path.length >= 2) || (b.instructions ?? []).some((i) => Array.isArray(i.params?.path) && i.params.path.length >= 2);

/**
 * The site map of session `id`'s shown (latest) iteration: one `terrain-path` per move of its
 * timeline, the waypoints, the start; with `dem`, the hillshade and the hazards drawn; hovering
 * a move's bar on the timeline puts the rover marker at the end of its path.
 */
async function checkMap(id, { dem }) {
  const s = await call('GET', `/api/v1/sessions/${id}`);
  const tl = await call('GET', `/api/v1/sessions/${id}/iterations/${s.iteration}/timeline`);
  const moves = tl.behaviors.filter(isMove).map((b) => b.id);
  const map = page.locator('[data-testid="terrain-map"]');
  await map.waitFor();
  check(moves.length >= 3, `the accepted plan has its moves (${moves.join(', ')})`);
  const drawn = await map.locator('[data-testid="terrain-path"]').evaluateAll((els) => els.map((e) => e.dataset.behavior));
  check(JSON.stringify(drawn) === JSON.stringify(moves), `the map has one terrain-path per move (${drawn.length})`);
  const scenario = (await call('GET', `/api/v1/jobs/${s.job_id}`)).scenario;
  check((await map.locator('[data-testid="terrain-waypoint"]').count()) === scenario.map.waypoints.length, 'every waypoint is on the map');
  check((await map.locator('[data-testid="terrain-rover-start"]').count()) === 1, "the rover's start is on the map");
  if (dem) {
    await map.locator('[data-testid="terrain-hillshade"]').waitFor({ state: 'attached' });
    const href = await map.locator('[data-testid="terrain-hillshade"]').getAttribute('href');
    check(href.startsWith('data:image/png'), 'the DEM is drawn as a hillshade in the browser');
    await map.locator('[data-testid="terrain-hazards"]').waitFor({ state: 'attached' });
    log('ok: the hazards are drawn over it');
  } else {
    await sleep(300);
    check((await map.locator('[data-testid="terrain-hillshade"]').count()) === 0, 'no hillshade without a DEM');
  }
  // Hovering a move on the timeline shows where it leaves the rover: the end of its path.
  const last = moves[moves.length - 1];
  const path = tl.behaviors.find((b) => b.id === last).path ?? null;
  await page.locator(`[data-testid="timeline-behavior"][data-id="${last}"]`).hover();
  const rover = map.locator('[data-testid="terrain-rover"]');
  await page.waitForFunction((b) => {
    const r = document.querySelector('[data-testid="terrain-rover"]');
    return r && r.getAttribute('visibility') === 'visible' && r.dataset.behavior === b;
  }, last);
  if (path) {
    const end = path[path.length - 1];
    const [cx, cy] = [Number(await rover.getAttribute('cx')), Number(await rover.getAttribute('cy'))];
    check(Math.abs(cx - end.x) < 1e-6 && Math.abs(cy + end.y) < 1e-6, `hovering ${last} puts the rover at the end of its path (${end.x}, ${end.y})`);
  }
  await waitText('[data-testid="terrain-map-facts"]', last);
  check((await map.locator(`[data-testid="terrain-path"][data-behavior="${last}"].hovered`).count()) === 1, 'and marks its path');
  await page.mouse.move(0, 0);
}

/** A full-page screenshot, and one of `part` (the plan in time, by default) at full size. */
async function shot(name, part = '.plan-time') {
  await mkdir(OUT, { recursive: true });
  const file = path.join(OUT, `${name}.png`);
  await page.screenshot({ path: file, fullPage: true });
  const close = path.join(OUT, `${name}.part.png`);
  await page.locator(part).first().screenshot({ path: close });
  log(`screenshots: ${file}, ${close}`);
  return file;
}

async function visibleRange() {
  const r = page.locator('[data-testid="timeline-range"]');
  return [Date.parse(await r.getAttribute('data-t0')), Date.parse(await r.getAttribute('data-t1'))];
}

async function walkTimeline() {
  const ce4 = await apiSession(SCENARIO, 'ce4-timeline');
  check(ce4.stage === 'accepted', `an accepted CE-4 session through the API (${ce4.id}, ${ce4.iteration} iterations)`);
  const timeline = await call('GET', `/api/v1/sessions/${ce4.id}/iterations/${ce4.iteration}/timeline`);

  // Opened by its URL, in a fresh page: everything is in the DOM without a click.
  await page.goto(`${base}/sessions/${ce4.id}`);
  await page.locator('[data-testid="timeline-behavior"]').first().waitFor();
  await waitText('#iteration-h', `Iteration ${ce4.iteration}`);
  const bars = await count('timeline-behavior');
  // Table 1's eleven behaviors and the charges the planner sized in (one or two).
  check(bars >= 12 && bars <= 13 && bars === timeline.behaviors.length, `/sessions/{id} shows ${bars} timeline bars, one per behavior`);
  const inserted = page.locator('[data-testid="timeline-behavior"][data-inserted="true"]');
  check((await inserted.count()) >= 1, 'the inserted behavior is marked');
  const insertedKind = timeline.behaviors.find((b) => b.inserted)?.behavior;
  check(/charge/.test(insertedKind ?? '') && (await inserted.first().getAttribute('aria-label')).includes(insertedKind), `the inserted one is the charge (${insertedKind})`);
  check((await count('timeline-window')) === 2, 'the 2 communication windows are shaded');
  check((await count('energy-plot')) === 1 && (await count('energy-floor')) === 1, 'the energy plot with its floor');
  check((await page.locator('[data-testid="energy-plot"] .energy-floor-label').textContent()).includes(String(timeline.floor)), `the floor is labelled (${timeline.floor} %)`);
  check((await count('consistency-report')) === 1, 'the consistency report');
  check((await count('timeline-coarse')) >= 11, 'the coarse plan is a second lane');
  check((await count('energy-breach')) === 0, 'no energy breach in an accepted plan');
  // The margins: p_success shown, each bar coloured by its risk (the API's figures).
  const margins = await call('GET', `/api/v1/sessions/${ce4.id}/iterations/${ce4.iteration}/margins?samples=10000&seed=1&spread=1`);
  await page.locator('[data-testid="margins-p-success"]').waitFor();
  const shownP = Number(await page.locator('[data-testid="margins-p-success"]').getAttribute('data-value'));
  check(shownP === margins.p_success, `the margins' p_success is shown (${shownP})`);
  const riskOf = (b) => { const p = Math.max(b.p_window_miss, b.p_energy_floor); return p >= 0.1 ? 'risk-high' : p >= 0.01 ? 'risk-medium' : p > 0 ? 'risk-low' : 'risk-none'; };
  let coloured = 0;
  for (const b of margins.behaviors) {
    const cls = await page.locator(`[data-testid="timeline-behavior"][data-id="${b.id}"]`).getAttribute('class');
    if (cls.split(' ').includes(riskOf(b))) coloured += 1;
  }
  check(coloured === margins.behaviors.length, `every bar carries its risk class (${coloured} of ${margins.behaviors.length})`);
  const drawMs = Number(await page.locator('svg.timeline').getAttribute('data-draw-ms'));
  log(`the CE-4 timeline drew in ${drawMs} ms`);
  await shot('ce4-timeline');

  // Reload keeps it; an old /#session= link opens it and becomes /sessions/{id}.
  await page.reload();
  await page.locator('[data-testid="timeline-behavior"]').first().waitFor();
  check((await count('timeline-behavior')) === bars, 'a reload keeps the session view');
  await page.goto(`${base}/#session=${ce4.id}`);
  await page.locator('[data-testid="timeline-behavior"]').first().waitFor();
  check(new URL(page.url()).pathname === `/sessions/${ce4.id}`, `an old #session= link opens the session at ${new URL(page.url()).pathname}`);

  // Hover shows a behavior's times, duration, energy and parameters.
  const firstBar = page.locator('[data-testid="timeline-behavior"]').first();
  await firstBar.hover();
  await page.locator('.tl-tip').waitFor({ state: 'visible' });
  const tipText = await page.locator('.tl-tip').textContent();
  check(['Start', 'End', 'Duration', 'Energy', 'Parameters'].every((w) => tipText.includes(w)), `hover shows the facts (${tipText.slice(0, 90)}…)`);
  await page.locator('[data-testid="timeline-behavior"][data-inserted="true"]').first().hover();
  await page.locator('.tl-tip').waitFor({ state: 'visible' });
  await shot('ce4-tooltip-inserted');

  // Keyboard: zoom and pan the visible range; Tab to a bar, Enter shows its instructions.
  await page.locator('svg.timeline').focus();
  const [a0, a1] = await visibleRange();
  await page.keyboard.press('+');
  const [b0, b1] = await visibleRange();
  check(Math.abs((b1 - b0) - (a1 - a0) / 2) < 2, `+ zooms in: the visible span goes from ${((a1 - a0) / 3.6e6).toFixed(2)} h to ${((b1 - b0) / 3.6e6).toFixed(2)} h`);
  await page.keyboard.press('ArrowRight');
  const [c0] = await visibleRange();
  check(c0 > b0, 'ArrowRight pans later');
  await page.keyboard.press('-');
  await page.keyboard.press('Home');
  const [d0, d1] = await visibleRange();
  check(Math.abs(d0 - a0) < 2 && Math.abs(d1 - a1) < 2, 'Home shows the whole plan again');
  await page.keyboard.press('Tab');
  const focused = await page.evaluate(() => document.activeElement?.dataset?.testid);
  check(focused === 'timeline-behavior', 'Tab reaches a bar');
  await page.keyboard.press('ArrowRight');
  const second = await page.evaluate(() => document.activeElement?.dataset?.id);
  check(second === timeline.behaviors[1].id, `ArrowRight moves to the next bar (${second})`);
  // A drawing the operator did not ask for (here a resize; the margins' colours arriving do
  // the same) replaces the bars but keeps the keyboard on the same one.
  const draws = Number(await page.locator('svg.timeline').getAttribute('data-draws'));
  await page.setViewportSize({ width: 1380, height: 1000 });
  await page.waitForFunction((n) => Number(document.querySelector('svg.timeline')?.dataset.draws) > n, draws);
  check((await page.evaluate(() => document.activeElement?.dataset?.id)) === second, 'a redraw keeps the focus on the bar');
  const redrawn = Number(await page.locator('svg.timeline').getAttribute('data-draws'));
  await page.setViewportSize({ width: 1400, height: 1000 });
  await page.waitForFunction((n) => Number(document.querySelector('svg.timeline')?.dataset.draws) > n, redrawn);
  await page.locator('.tl-tip').waitFor({ state: 'visible' });
  await page.keyboard.press('Enter');
  await page.locator('[data-testid="timeline-instruction"]').first().waitFor();
  const nInstr = await count('timeline-instruction');
  check(nInstr === timeline.behaviors[1].instructions.length, `Enter shows the ${nInstr} virtual instructions of ${second}`);
  check((await page.evaluate(() => document.activeElement?.dataset?.id)) === second, 'focus stays on the bar');
  await page.getByRole('button', { name: 'Show all instructions' }).click();
  check((await page.getByRole('button', { name: 'Zoom in' }).count()) === 1, 'the zoom buttons are named for keyboard and screen-reader users');
  const all = timeline.behaviors.reduce((n, b) => n + b.instructions.length, 0);
  check((await count('timeline-instruction')) === all, `every behavior's instructions (${all})`);
  await shot('ce4-timeline-instructions');

  // A finding of an earlier iteration highlights its behavior.
  if (ce4.iteration > 1) {
    await page.getByRole('button', { name: 'Iteration 1', exact: true }).click();
    await waitText('#iteration-h', 'Iteration 1');
    await page.locator('[data-testid="timeline-behavior"]').first().waitFor();
    const finding = page.locator('[data-testid="report-finding"]').first();
    if (await finding.count()) {
      const id = await finding.getAttribute('data-behavior');
      await finding.getByRole('button').click();
      await page.locator(`[data-testid="timeline-behavior"][data-id="${id}"].selected`).waitFor();
      check(true, `choosing the finding of ${id} highlights it on the timeline`);
      await shot('ce4-iteration-1-finding');
    } else {
      log('iteration 1 has no finding to choose');
    }
  }

  // The late-charge session: the diff of its last two iterations.
  const late = await apiSession(LATE_CHARGE, 'late-charge');
  const its = (await call('GET', `/api/v1/sessions/${late.id}/iterations`)).items.map((i) => i.number);
  check(its.length >= 2, `the late-charge session has ${its.length} iterations (${late.stage})`);
  const [from, to] = its.slice(-2);
  log(`late-charge: the diff of iterations ${from} and ${to}`);
  await page.goto(`${base}/sessions/${late.id}`);
  await waitText('#iteration-h', `Iteration ${to}`);
  await page.locator('#diff-summary').waitFor();
  check(
    (await page.locator('#diff-summary').getAttribute('data-from')) === String(from) &&
      (await page.locator('#diff-summary').getAttribute('data-to')) === String(to),
    `the diff compares iteration ${from} with ${to}: ${await page.locator('#diff-summary').textContent()}`,
  );
  const diffRows = await count('diff-row');
  const [ta, tb] = await Promise.all([from, to].map((k) => call('GET', `/api/v1/sessions/${late.id}/iterations/${k}/timeline`)));
  // What differs by the API: a behavior's fine span or energy, or its coarse span (by half a
  // second or a hundredth of a percent, as the console counts).
  const far = (x, y) => Math.abs(Date.parse(x) - Date.parse(y)) >= 500;
  const spanFar = (x, y) => far(x.start, y.start) || Math.abs(Date.parse(x.end) - Date.parse(x.start) - (Date.parse(y.end) - Date.parse(y.start))) >= 500;
  const coarseFar = (x, y) => (x && y ? spanFar(x, y) : Boolean(x) !== Boolean(y));
  const differs = (a, b) =>
    !a || spanFar(a, b) || Math.abs(a.energy_end - b.energy_end) >= 0.01 || Math.abs(a.energy_start - b.energy_start) >= 0.01 || coarseFar(a.coarse, b.coarse);
  const changed =
    tb.behaviors.filter((b) => differs(ta.behaviors.find((x) => x.id === b.id), b)).length +
    ta.behaviors.filter((a) => !tb.behaviors.some((b) => b.id === a.id)).length;
  const kinds = await page.locator('[data-testid="diff-row"]').evaluateAll((rows) => rows.map((r) => `${r.dataset.behavior}:${r.dataset.kind}`));
  log(`late-charge diff ${from} → ${to}: ${kinds.join(', ')}`);
  check(diffRows === changed, `the diff lists the ${diffRows} behaviors that differ (the API says ${changed})`);
  check(diffRows > 0, 'something changed between the last two iterations');
  check((await page.locator('#diff-summary').textContent()).includes('Report: inconsistent'), 'the diff shows the report going from inconsistent to its next verdict');
  const marked = await page.locator('[data-testid="timeline-behavior"][class*="diff-"]').count();
  check(marked === diffRows - kinds.filter((k) => k.endsWith(':removed')).length, `the changed behaviors are highlighted on the timeline (${marked})`);
  check((await page.locator('[data-testid="timeline-coarse"].marked').count()) > 0, 'and their coarse spans');
  check((await count('timeline-compare')) === ta.behaviors.length, `iteration ${from} is drawn as a lane to compare with`);
  // The server's diff: every change with its cause.
  const served = await (await fetch(`${base}/api/v1/sessions/${late.id}/iterations/${to}/diff?against=${from}`)).json();
  await page.locator('[data-testid="diff-causes"] li').first().waitFor();
  const causes = await page.locator('[data-testid="diff-causes"] li').allTextContents();
  check(causes.length === Math.min(served.changes.length, 200) && served.changes.length > 0, `the diff lists the ${causes.length} changes the server gives, each with its cause`);
  check(causes.every((c) => c.split(':').slice(1).join(':').trim().length > 10), 'every change has a cause');
  check(await page.locator('[data-testid="diff-causes"]').isVisible(), 'the causes are shown');
  log(`first cause: ${causes[0]}`);
  await shot('late-charge-diff', '.iter-detail');
  if (its.length >= 3) {
    await page.locator('#diff-from').focus();
    await page.locator('#diff-from').selectOption(String(its[0]));
    await waitText('#diff-summary', `Iteration ${its[0]} →`);
    check((await page.evaluate(() => document.activeElement?.id)) === 'diff-from', 'choosing another iteration to compare keeps the focus');
  }

  // 1,000 behaviors: the timeline component on synthetic data, timed in the page.
  const timing = await page.evaluate(async () => {
    const { createTimeline } = await import('/console/timeline.js');
    const t0 = Date.parse('2019-12-23T22:31:50.000Z');
    const iso = (ms) => new Date(ms).toISOString();
    const behaviors = [];
    const energy = [];
    const thresholds = [];
    let t = t0;
    let e = 100;
    for (let i = 0; i < 1000; i++) {
      const dur = (8 + (i % 7) * 3) * 60_000;
      const inserted = i % 9 === 8;
      const instructions = [0, 1, 2].map((k) => ({ name: `step_${k}`, start: iso(t + (k * dur) / 3), end: iso(t + ((k + 1) * dur) / 3), params: { k } }));
      const e1 = inserted ? Math.min(100, e + 30) : Math.max(25, e - 4);
      behaviors.push({
        id: `b${String(i + 1).padStart(4, '0')}`, behavior: inserted ? 'charge' : i % 2 ? 'move' : 'perceive',
        start: iso(t), end: iso(t + dur), energy_start: e, energy_end: e1, params: { site: `W${i}` }, inserted,
        note: '', instructions, coarse: inserted ? undefined : { start: iso(t - 60_000), end: iso(t + dur - 120_000) },
      });
      energy.push({ t: iso(t), energy: e }, { t: iso(t + dur / 3), energy: (2 * e + e1) / 3 }, { t: iso(t + (2 * dur) / 3), energy: (e + 2 * e1) / 3 }, { t: iso(t + dur), energy: e1 });
      if (i % 5 === 0) thresholds.push({ id: behaviors[i].id, energy: 30 });
      e = e1;
      t += dur + 60_000;
    }
    const data = {
      start: iso(t0), floor: 20, thresholds, behaviors, energy,
      windows: [{ index: 0, start: iso(t0), end: iso(t0 + (t - t0) / 2) }, { index: 1, start: iso(t0 + (t - t0) * 0.6), end: iso(t) }],
    };
    const root = document.createElement('div');
    root.className = 'tl-root';
    document.getElementById('session-view').prepend(root);
    const start = performance.now();
    const ctl = createTimeline(root, data);
    const first = performance.now() - start;
    const bars = root.querySelectorAll('[data-testid="timeline-behavior"]').length;
    // Redraws: zoom in and out with the keyboard, and show every instruction.
    const svg = root.querySelector('svg.timeline');
    const key = (k) => svg.dispatchEvent(new KeyboardEvent('keydown', { key: k, bubbles: true }));
    const redraws = [];
    for (const k of ['+', '+', '-', '-', 'Home']) {
      key(k);
      redraws.push(ctl.drawMs);
    }
    root.querySelector('button[aria-pressed]').click();
    const expanded = ctl.drawMs;
    const instr = root.querySelectorAll('[data-testid="timeline-instruction"]').length;
    root.querySelector('button[aria-pressed]').click();
    return { first, draw: ctl.drawMs, redraws, expanded, bars, instr };
  });
  log(`1,000 behaviors: first drawing ${timing.first.toFixed(1)} ms (createTimeline, performance.now()), ` +
    `redraws ${timing.redraws.map((x) => x.toFixed(1)).join(', ')} ms, with every instruction (${timing.instr}) ${timing.expanded.toFixed(1)} ms`);
  check(timing.bars === 1000, 'the synthetic timeline has 1,000 bars');
  // One slow redraw on a loaded machine (a collection, the other core busy) is not the
  // drawing's cost: the first drawing and the median redraw are.
  const median = [...timing.redraws].sort((a, b) => a - b)[Math.floor(timing.redraws.length / 2)];
  check(timing.first < 200 && median < 200, `drawing 1,000 behaviors takes under 200 ms (first ${timing.first.toFixed(1)} ms, median redraw ${median.toFixed(1)} ms)`);
  await page.locator('.tl-root').first().scrollIntoViewIfNeeded();
  await shot('timeline-1000-behaviors', '.tl-root');
}

/** The CE-4 day over its DEM and hazard mask, uploaded as terrains: the map draws them. */
async function walkTerrain() {
  const upload = async (file, kind) => {
    const res = await fetch(`${base}/api/v1/terrains?kind=${kind}`, {
      method: 'POST',
      headers: { 'content-type': 'image/tiff' },
      body: await readFile(path.join(TERRAIN_DIR, file)),
    });
    check(res.status === 201 || res.status === 200, `${file} is stored as a terrain (${res.status})`);
    return (await res.json()).id;
  };
  const scenario = JSON.parse(await readFile(TERRAIN, 'utf8'));
  scenario.map.terrain = { dem: `terrain:${await upload('dem.tif', 'dem')}`, hazards: `terrain:${await upload('hazards.tif', 'hazards')}` };
  const file = path.join(tmpdir(), `hpom-e2e-terrain-${Date.now()}.json`);
  await writeFile(file, JSON.stringify(scenario));
  const s = await apiSession(file, 'ce4-terrain');
  check(s.stage === 'accepted', `the CE-4 day over its DEM is accepted (${s.id})`);
  await page.goto(`${base}/sessions/${s.id}`);
  await page.locator('[data-testid="timeline-behavior"]').first().waitFor();
  await checkMap(s.id, { dem: true });
  await page.locator('[data-testid="terrain-map"]').scrollIntoViewIfNeeded();
  await shot('terrain-map', '[data-testid="terrain-map"]');
}

let failed = false;
try {
  const walks = { ce4: walkCe4, revision: walkRevision, polling: walkPollingAndCancel, timeline: walkTimeline, terrain: walkTerrain };
  const only = (process.env.HPOM_CONSOLE_WALKS || Object.keys(walks).join(',')).split(',');
  for (const name of only) await walks[name.trim()]();
  check(pageErrors.length === 0, `no script errors (${pageErrors.map((e) => e.message)})`);
  log('console e2e: all checks passed');
} catch (e) {
  failed = true;
  console.error(e.stack ?? String(e));
  for (const err of pageErrors) console.error(`script error in the page: ${err.stack ?? err}`);
  const shot = path.join(tmpdir(), `hpom-console-e2e-${Date.now()}.png`);
  try {
    await page.screenshot({ path: shot, fullPage: true });
    console.error(`screenshot: ${shot}`);
  } catch (s) {
    console.error(`no screenshot: ${s.message}`);
  }
} finally {
  await browser.close();
}
process.exit(failed ? 1 : 0);
