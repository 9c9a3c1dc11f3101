// The site map beside the plan in time: the job's map in the site frame (x east to the right,
// y north up) — the DEM as a hillshade when the scenario's `map.terrain.dem` names a stored
// terrain (`terrain:ID`, drawn here in the browser from GET /api/v1/terrains/{id}/elevation),
// its hazards in red, the waypoints with their names and the edges between them, the rover's
// start, and one path per move of the iteration shown (the timeline's behaviors: a move's
// `path`, or else the `path` parameter of its instructions). Hovering a behavior on the
// timeline puts a rover marker where that behavior leaves the rover; a finding or an
// infeasibility that names a move highlights its path; the side text gives a path's figures.
// Nothing is loaded from outside.

import { api } from './api.js';
import { h, num } from './dom.js';

const NS = 'http://www.w3.org/2000/svg';
/** The preview's longer side, in cells: enough for a map a few hundred pixels wide. */
const PREVIEW_SIDE = 256;
/** How much steeper than they are slopes are shaded (lunar sites are gentle). */
const EXAGGERATION = 3;

/** An SVG element with attributes (null and undefined are skipped) and children. */
function s(tag, attrs, ...children) {
  const el = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs ?? {})) if (v !== null && v !== undefined) el.setAttribute(k, String(v));
  for (const c of children) if (c !== null && c !== undefined && c !== false) el.append(c);
  return el;
}

/** The stored terrain a `map.terrain` name refers to (`terrain:ID`), or null. */
export function terrainId(name) {
  const m = /^terrain:([0-9a-fA-F-]{36})$/.exec(name ?? '');
  return m ? m[1] : null;
}

/** A point `{x, y}` (or `[x, y]`), or null. */
function point(p) {
  if (Array.isArray(p) && p.length >= 2 && Number.isFinite(p[0]) && Number.isFinite(p[1])) return { x: p[0], y: p[1], z: p[2] };
  if (p && Number.isFinite(p.x) && Number.isFinite(p.y)) return p;
  return null;
}

/** A move's path: the behavior's own `path`, else its instructions' `path` parameter. */
export function pathOf(b) {
  const read = (list) => {
    if (!Array.isArray(list) || list.length < 2) return null;
    const pts = list.map(point);
    return pts.every(Boolean) ? pts : null;
  };
  const own = read(b.path);
  if (own) return own;
  for (const i of b.instructions ?? []) {
    const p = read(i.params?.path);
    if (p) return p;
  }
  return null;
}

/** Where the scenario's rover starts: a waypoint's name or a point. */
function startOf(scenario, waypoints) {
  const p = scenario?.rover?.position;
  if (typeof p === 'string') return waypoints.get(p) ?? null;
  return point(p);
}

/** The length of a polyline, metres (3-D when it has heights). */
function lengthOf(pts) {
  let m = 0;
  for (let i = 1; i < pts.length; i++) {
    const dz = Number.isFinite(pts[i].z) && Number.isFinite(pts[i - 1].z) ? pts[i].z - pts[i - 1].z : 0;
    m += Math.hypot(pts[i].x - pts[i - 1].x, pts[i].y - pts[i - 1].y, dz);
  }
  return m;
}

/** A move's figures for people. */
function figures(move) {
  const b = move.b;
  const range = (r) => (Array.isArray(r) && r.length === 2 ? `${num(r[0], 1)} to ${num(r[1], 1)}°` : null);
  const parts = [`${num(b.path_length_m ?? lengthOf(move.pts), 2)} m`];
  if (Number.isFinite(b.climb_m)) parts.push(`climb ${num(b.climb_m, 2)} m`);
  if (Number.isFinite(b.max_slope_deg)) parts.push(`steepest slope ${num(b.max_slope_deg, 1)}°`);
  if (range(b.pitch_deg)) parts.push(`pitch ${range(b.pitch_deg)}`);
  if (range(b.roll_deg)) parts.push(`roll ${range(b.roll_deg)}`);
  parts.push(`${move.pts.length} points`);
  return `${b.behavior} ${b.id}${b.params?.to ? ` to ${b.params.to}` : ''}: ${parts.join(', ')}`;
}

/** A hillshade (tinted by elevation) of a preview grid, as a PNG data URL; null without known cells. */
function hillshade(g) {
  const { width: w, height: hgt, values: v, cell_m: cell } = g;
  if (!(w > 0 && hgt > 0) || g.min === null || g.max === null) return null;
  const canvas = document.createElement('canvas');
  canvas.width = w;
  canvas.height = hgt;
  const ctx = canvas.getContext('2d');
  const img = ctx.createImageData(w, hgt);
  const at = (c, r) => {
    const z = c >= 0 && c < w && r >= 0 && r < hgt ? v[r * w + c] : null;
    return z === null || z === undefined ? null : z;
  };
  // Light from the north-west, 45° up; x east, y north (row 0 is the north edge).
  const az = (315 * Math.PI) / 180;
  const alt = Math.PI / 4;
  const L = [Math.cos(alt) * Math.sin(az), Math.cos(alt) * Math.cos(az), Math.sin(alt)];
  const span = g.max - g.min || 1;
  for (let r = 0; r < hgt; r++) {
    for (let c = 0; c < w; c++) {
      const z = at(c, r);
      const k = 4 * (r * w + c);
      if (z === null) continue; // unknown ground stays transparent
      const side = (a, b, d) => (a !== null && b !== null ? (a - b) / (2 * d) : a !== null ? (a - z) / d : b !== null ? (z - b) / d : 0);
      const dzdx = side(at(c + 1, r), at(c - 1, r), cell) * EXAGGERATION;
      const dzdy = side(at(c, r - 1), at(c, r + 1), cell) * EXAGGERATION;
      const n = Math.hypot(dzdx, dzdy, 1);
      const shade = Math.max(0, (-dzdx * L[0] - dzdy * L[1] + L[2]) / n);
      const t = (z - g.min) / span;
      // Tint: low ground darker and cooler, high ground lighter and warmer.
      const base = [110 + 90 * t, 105 + 80 * t, 100 + 60 * t];
      const f = 0.35 + 0.9 * shade;
      img.data[k] = Math.min(255, base[0] * f);
      img.data[k + 1] = Math.min(255, base[1] * f);
      img.data[k + 2] = Math.min(255, base[2] * f);
      img.data[k + 3] = 255;
    }
  }
  ctx.putImageData(img, 0, 0);
  return canvas.toDataURL('image/png');
}

/** A hazard mask's preview as red cells on transparent ground, a PNG data URL. */
function hazardImage(g) {
  const canvas = document.createElement('canvas');
  canvas.width = g.width;
  canvas.height = g.height;
  const ctx = canvas.getContext('2d');
  const img = ctx.createImageData(g.width, g.height);
  g.values.forEach((x, i) => {
    if (x) img.data.set([207, 34, 46, 170], 4 * i);
  });
  ctx.putImageData(img, 0, 0);
  return canvas.toDataURL('image/png');
}

/** The preview of stored terrain `id`, read once per page. */
const previews = new Map();
function previewOf(id) {
  if (!previews.has(id)) {
    const p = api('GET', `/api/v1/terrains/${id}/elevation?max_side=${PREVIEW_SIDE}`);
    p.catch(() => previews.delete(id));
    previews.set(id, p);
  }
  return previews.get(id);
}

/**
 * Draws the map of `scenario` with the moves of `timeline` (the timeline endpoint's data)
 * into `root`; `flagged` is the set of behavior ids a finding or an infeasibility names.
 * Returns null (and draws nothing) when the scenario has no map; else a controller:
 * `hover(id)` (a behavior on the timeline, or null) and `highlight(id)`.
 */
export function createMap(root, scenario, timeline, flagged = new Set()) {
  const map = scenario?.map;
  const waypoints = new Map((map?.waypoints ?? []).filter((w) => point(w)).map((w) => [w.name, w]));
  const demId = terrainId(map?.terrain?.dem);
  if (!map || (waypoints.size === 0 && !demId)) return null;
  const start = startOf(scenario, waypoints);
  const behaviors = timeline?.behaviors ?? [];
  const moves = behaviors.map((b) => ({ b, pts: pathOf(b) })).filter((m) => m.pts);

  // Where each behavior leaves the rover: the end of its path, else where the one before left it.
  const where = new Map();
  let here = start;
  for (const b of behaviors) {
    const pts = pathOf(b);
    if (pts) here = pts[pts.length - 1];
    where.set(b.id, here);
  }

  // The view: everything drawn but the rasters, padded, never flatter than 2:5.
  const xs = [];
  const ys = [];
  const take = (p) => {
    if (p) {
      xs.push(p.x);
      ys.push(p.y);
    }
  };
  waypoints.forEach(take);
  take(start);
  for (const m of moves) m.pts.forEach(take);
  if (!xs.length) {
    xs.push(0);
    ys.push(0);
  }
  let [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  let w = Math.max(x1 - x0, 2);
  let hgt = Math.max(y1 - y0, 2, w * 0.4);
  w = Math.max(w, hgt * 1.2);
  const cx = (x0 + x1) / 2;
  const cy = (y0 + y1) / 2;
  w *= 1.2;
  hgt *= 1.25;
  [x0, x1, y0, y1] = [cx - w / 2, cx + w / 2, cy - hgt / 2, cy + hgt / 2];
  const u = w / 700; // metres per CSS pixel, about
  const Y = (y) => -y;

  const terrainLayer = s('g', { class: 'map-rasters' });
  const edges = s('g', { class: 'map-edges' });
  for (const e of map.edges ?? []) {
    const a = waypoints.get(e.from);
    const b = waypoints.get(e.to);
    if (a && b) edges.append(s('line', { class: 'map-edge', x1: a.x, y1: Y(a.y), x2: b.x, y2: Y(b.y) }));
  }
  const grid = s('g', { class: 'map-obstacles' });
  const gm = map.grid;
  if (gm && gm.origin && gm.cell_m > 0) {
    for (const [c, r] of gm.obstacles ?? []) {
      grid.append(s('rect', { class: 'map-hazard', x: gm.origin.x + c * gm.cell_m, y: Y(gm.origin.y + (r + 1) * gm.cell_m), width: gm.cell_m, height: gm.cell_m }));
    }
  }
  const facts = h('p', { class: 'map-facts', 'data-testid': 'terrain-map-facts', 'aria-live': 'polite' });
  const paths = new Map();
  const pathLayer = s('g', { class: 'map-paths' });
  for (const m of moves) {
    const d = m.pts.map((p, i) => `${i ? 'L' : 'M'}${p.x},${Y(p.y)}`).join(' ');
    const text = figures(m);
    const el = s('path', {
      class: `map-path${flagged.has(m.b.id) ? ' highlight' : ''}`,
      d,
      'data-testid': 'terrain-path',
      'data-behavior': m.b.id,
      tabindex: '0',
      role: 'img',
      'aria-label': text,
    }, s('title', null, text));
    const show = () => {
      facts.textContent = text;
      moveRover(m.b.id);
    };
    el.addEventListener('pointerover', show);
    el.addEventListener('focus', show);
    paths.set(m.b.id, el);
    pathLayer.append(el);
  }
  const marks = s('g', { class: 'map-waypoints' });
  for (const wp of waypoints.values()) {
    marks.append(
      s('circle', { class: 'map-waypoint', cx: wp.x, cy: Y(wp.y), r: 3.5 * u, 'data-testid': 'terrain-waypoint', 'data-name': wp.name }),
      s('text', { class: 'map-label', x: wp.x + 5 * u, y: Y(wp.y) - 5 * u, 'font-size': 11 * u, 'stroke-width': 2.5 * u }, wp.name),
    );
  }
  const startMark = start &&
    s('rect', {
      class: 'map-start',
      'data-testid': 'terrain-rover-start',
      x: start.x - 5 * u,
      y: Y(start.y) - 5 * u,
      width: 10 * u,
      height: 10 * u,
    }, s('title', null, `The rover's start (${num(start.x, 2)}, ${num(start.y, 2)})`));
  const rover = s('circle', { class: 'map-rover', 'data-testid': 'terrain-rover', r: 6 * u, cx: 0, cy: 0, visibility: 'hidden' });
  const svg = s(
    'svg',
    {
      class: 'terrain-map-svg',
      viewBox: `${x0} ${Y(y1)} ${w} ${hgt}`,
      preserveAspectRatio: 'xMidYMid meet',
      role: 'group',
      'aria-label': `Site map: ${waypoints.size} waypoints and ${moves.length} planned moves, x east, y north (metres)`,
    },
    s('rect', { class: 'map-bg', x: x0, y: Y(y1), width: w, height: hgt }),
    terrainLayer,
    grid,
    edges,
    pathLayer,
    marks,
    startMark,
    rover,
  );
  // A scale bar of a round length: the SVG may be letterboxed, so no width is stated.
  const bar = niceLength(w / 5);
  const bx = x0 + 8 * u;
  const by = Y(y0) - 8 * u;
  const scale = s(
    'g',
    { class: 'map-scale', 'data-testid': 'terrain-scale' },
    s('line', { x1: bx, y1: by, x2: bx + bar, y2: by, 'stroke-width': 2 * u }),
    s('text', { x: bx, y: by - 4 * u, 'font-size': 10 * u }, `${bar} m; north up`),
  );
  svg.append(scale);
  const note = h('p', { class: 'hint' }, moves.length
    ? `${moves.length} planned move${moves.length === 1 ? '' : 's'}; hover a behavior on the timeline to see where the rover is, or a path for its figures.`
    : 'No move in this iteration.');
  root.replaceChildren(
    h('section', { class: 'terrain-map', 'data-testid': 'terrain-map', 'aria-labelledby': 'terrain-map-h' },
      h('h5', { id: 'terrain-map-h' }, 'Site map'), svg, facts, note),
  );

  function moveRover(id) {
    const p = id ? where.get(id) : null;
    if (!p) {
      rover.setAttribute('visibility', 'hidden');
      return;
    }
    rover.setAttribute('cx', p.x);
    rover.setAttribute('cy', Y(p.y));
    rover.setAttribute('visibility', 'visible');
    rover.dataset.behavior = id;
  }

  /** Places the raster `url` at `bounds`. */
  function place(url, bounds, cls) {
    if (!url || !bounds) return;
    terrainLayer.append(s('image', {
      class: cls,
      href: url,
      x: bounds.min_x,
      y: Y(bounds.max_y),
      width: bounds.max_x - bounds.min_x,
      height: bounds.max_y - bounds.min_y,
      preserveAspectRatio: 'none',
      'data-testid': cls === 'map-dem' ? 'terrain-hillshade' : 'terrain-hazards',
    }));
  }
  // The rasters come later; the DEM first, the hazards over it.
  const hazardId = terrainId(map.terrain?.hazards);
  (async () => {
    try {
      if (demId) {
        const g = await previewOf(demId);
        place(hillshade(g), g.bounds, 'map-dem');
      }
      if (hazardId) {
        const g = await previewOf(hazardId);
        place(hazardImage(g), g.bounds, 'map-hazards');
      }
    } catch (err) {
      facts.textContent = `The terrain could not be read: ${err.message}`;
    }
  })();

  return {
    /** Shows where behavior `id` leaves the rover (null: hides the marker), and its path's figures. */
    hover(id) {
      moveRover(id);
      for (const el of paths.values()) el.classList.toggle('hovered', el.dataset.behavior === id);
      const m = moves.find((x) => x.b.id === id);
      if (m) facts.textContent = figures(m);
    },
    /** Highlights behavior `id`'s path (a finding chosen). */
    highlight(id) {
      paths.get(id)?.classList.add('highlight');
    },
    svg,
  };
}

/** The round length (1, 2 or 5 × 10^k metres) at or below `x`. */
function niceLength(x) {
  const k = 10 ** Math.floor(Math.log10(Math.max(x, 1e-3)));
  return [5, 2, 1].map((m) => m * k).find((v) => v <= x) ?? k;
}
