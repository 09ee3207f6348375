// The nipath viewer: load a map, place robots, plan through the service, look at the answer.
// Everything it needs is served by the service itself (no CDN); robot ids and every other
// string from a file or a response are put into the page as text, never as markup.
"use strict";

const NS = "http://www.w3.org/2000/svg";
// One colour per robot: the same list as nipath.render.robot_colours (the first twelve
// fixed and colour-blind-safe, then golden-angle hues, all different).
const PALETTE = ["#0072b2", "#e69f00", "#009e73", "#cc79a7", "#56b4e9", "#d55e00",
  "#332288", "#117733", "#882255", "#44aa99", "#999933", "#aa4499"];

function hslHex(hue, sat, light) {
  const c = (1 - Math.abs(2 * light - 1)) * sat;
  const h = (((hue % 360) + 360) % 360) / 60;
  const x = c * (1 - Math.abs((h % 2) - 1));
  const rgb = [[c, x, 0], [x, c, 0], [0, c, x], [0, x, c], [x, 0, c], [c, 0, x]][Math.floor(h) % 6];
  const m = light - c / 2;
  return "#" + rgb.map((v) => Math.floor((v + m) * 255 + 0.5).toString(16).padStart(2, "0")).join("");
}

function robotColours(n) {
  const out = PALETTE.slice(0, n);
  const seen = new Set(out);
  for (let i = PALETTE.length; i < n; i++) {
    let hue = i * 137.508;
    let light = [0.32, 0.45, 0.58][i % 3];
    let colour = hslHex(hue, 0.7, light);
    while (seen.has(colour)) {
      hue += 7.3;
      light = 0.25 + ((light - 0.25 + 0.013) % 0.4);
      colour = hslHex(hue, 0.7, light);
    }
    seen.add(colour);
    out.push(colour);
  }
  return out;
}
const DISCARD = "#d00000";
// The reasons of the response in words (the same sentences as nipath.render.REASON_TEXT).
const REASON_TEXT = {
  no_path: "no route left in the visibility graph",
  attempts_exhausted: "every attempt collided; its attempt budget is spent",
  turning_radius_unmet: "no attempt could meet the turning radius at its corners",
  not_certified: "the verifier rejected its path, so it was taken out",
};
const MAP_PX = 800;
const LABEL_SIZE = 11;
// Where a label may go round its point (as nipath.render.place_labels): beside it first,
// then further out, joined to its point by a leader line.
const LABEL_RINGS = [7, 16, 28, 44, 64];
const LABEL_DIRECTIONS = [[1, -1], [1, 1], [-1, -1], [-1, 1], [1, 0], [-1, 0], [0, -1], [0, 1]];
const MARGIN = { left: 56, top: 16, right: 16, bottom: 44 };

const state = {
  map: null,        // the request's map, as sent to the service
  outline: null,    // {obstacles, bounds, y_up} from POST /map
  mapName: "",
  robots: [],       // {id, source, destination}
  pending: null,    // a source waiting for its destination
  response: null,
  requestBody: null,
  vda5050: false,
  extra: {},        // fields of a loaded request that the form does not show (motion, ...)
  view: null,       // {x0, y0, x1, y1} in map units once zoomed or panned; null: fit
  t: 0,             // the time slider, s
  playing: null,    // the animation frame of Play, while it plays
  dragged: false,   // the pointer moved between down and up: a pan, not a click
};
// What the form sets: everything else of a loaded request is kept as it was.
const FORM_FIELDS = ["map", "robots", "turning_radius", "robot_radius", "clearance", "max_attempts",
  "smoothing", "strategy", "order", "waves"];
// The fields of motion the form shows; any other field of a loaded motion is kept.
const MOTION_FIELDS = ["max_speed", "max_accel", "max_decel", "max_lateral_accel", "units_per_meter"];
const DEFAULT_MOTION = { max_speed: 1.5, max_accel: 0.5 };

const $ = (id) => document.getElementById(id);

function el(name, attrs, parent) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, String(v));
  if (parent) parent.appendChild(node);
  return node;
}

// What closed a robot's way (properties.blocked_by), as nipath.render.blocked_text says it.
const BLOCKER_TEXT = { parked: "parked at", source: "at its source", corridor: "in the corridor at", path: "whose path meets it at" };

function blockedText(blocked) {
  if (!Array.isArray(blocked) || !blocked.length) return "";
  const parts = blocked.slice(0, 3).map((b) => {
    const [x, y] = b.at || [0, 0];
    return `${b.robot_id}, ${BLOCKER_TEXT[b.as] || b.as} (${Number(x).toPrecision(3)}, ${Number(y).toPrecision(3)})`;
  });
  return "blocked by " + parts.join("; ") + (blocked.length > 3 ? ` and ${blocked.length - 3} more` : "");
}

function reasonText(code) {
  if (code === null || code === undefined) return "";
  return REASON_TEXT[code] || String(code);
}

function headers(extra) {
  const h = Object.assign({}, extra || {});
  const key = $("api-key").value.trim();
  if (key) h.Authorization = "Bearer " + key;
  return h;
}

async function problemText(resp) {
  // Errors are application/problem+json: say the detail and every listed error.
  try {
    const body = await resp.json();
    const lines = [`${resp.status}: ${body.detail || body.title || "error"}`];
    for (const e of body.errors || []) {
      if (e.location || e.detail) lines.push(`  ${e.location || "(body)"}: ${e.detail}`);
    }
    return lines.join("\n");
  } catch (err) {
    return `${resp.status}: ${resp.statusText}`;
  }
}

function showError(text) {
  $("error").textContent = text || "";
}

// ----- the frame: map units <-> pixels -------------------------------------------------

function bbox(pts) {
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (const [x, y] of pts) {
    x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y);
  }
  return { x0, y0, x1, y1 };
}

function padded(b, frac) {
  const pad = frac * Math.max(b.x1 - b.x0, b.y1 - b.y0, 1e-9);
  return { x0: b.x0 - pad, y0: b.y0 - pad, x1: b.x1 + pad, y1: b.y1 + pad };
}

function fitExtent() {
  // Everything there is to see: the bounds, the drawing's page (an SVG map's viewBox),
  // the obstacles, every robot and every planned path, with a margin round it all.
  const o = state.outline;
  const pts = [];
  if (o && o.bounds) pts.push([o.bounds[0], o.bounds[1]], [o.bounds[2], o.bounds[3]]);
  if (o && o.page) pts.push([o.page[0], o.page[1]], [o.page[2], o.page[3]]);
  if (o) for (const poly of o.obstacles) for (const p of poly) pts.push(p);
  for (const r of state.robots) pts.push(r.source, r.destination);
  if (state.pending) pts.push(state.pending);
  for (const ft of state.response ? state.response.features : []) {
    for (const seg of (ft.properties && ft.properties.segments) || []) for (const p of seg.points) pts.push(p);
  }
  if (!pts.length) return { x0: 0, y0: 0, x1: 100, y1: 100 };
  return padded(bbox(pts), 0.04);
}

function extent() {
  return state.view || fitExtent();
}

function makeFrame() {
  const e = extent();
  const scale = MAP_PX / Math.max(e.x1 - e.x0, e.y1 - e.y0);
  const yUp = state.outline ? state.outline.y_up : true;
  return {
    e, scale, yUp,
    width: (e.x1 - e.x0) * scale,
    height: (e.y1 - e.y0) * scale,
    px(x, y) {
      const v = yUp ? e.y1 - y : y - e.y0;
      return [MARGIN.left + (x - e.x0) * scale, MARGIN.top + v * scale];
    },
    map(u, v) {
      const x = e.x0 + (u - MARGIN.left) / scale;
      const dy = (v - MARGIN.top) / scale;
      return [x, yUp ? e.y1 - dy : e.y0 + dy];
    },
  };
}

function niceStep(span) {
  const raw = span / 6;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * mag >= raw) return m * mag;
  return 10 * mag;
}

function round(v) {
  return Math.round(v * 1000) / 1000;
}

// ----- drawing ---------------------------------------------------------------------------

function drawAxes(svg, f) {
  // Ticks of the part of the map in view (the frame's extent, whatever the zoom).
  const g = el("g", { id: "axes", stroke: "#444", fill: "#333", "font-size": 11 }, svg);
  el("rect", { x: MARGIN.left, y: MARGIN.top, width: f.width, height: f.height, fill: "none" }, g);
  for (const axis of ["x", "y"]) {
    const lo = axis === "x" ? f.e.x0 : f.e.y0;
    const hi = axis === "x" ? f.e.x1 : f.e.y1;
    const step = niceStep(hi - lo);
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
      const label = String(round(v));
      if (axis === "x") {
        const [u] = f.px(v, f.e.y0);
        const b = MARGIN.top + f.height;
        el("line", { x1: u, y1: b, x2: u, y2: b + 5 }, g);
        el("text", { x: u, y: b + 17, "text-anchor": "middle", stroke: "none" }, g).textContent = label;
      } else {
        const [, w] = f.px(f.e.x0, v);
        el("line", { x1: MARGIN.left - 5, y1: w, x2: MARGIN.left, y2: w }, g);
        el("text", { x: MARGIN.left - 8, y: w + 4, "text-anchor": "end", stroke: "none" }, g).textContent = label;
      }
    }
  }
  el("text", { x: MARGIN.left + f.width / 2, y: MARGIN.top + f.height + 36, "text-anchor": "middle", stroke: "none" }, g)
    .textContent = "x (map units)";
  const mid = MARGIN.top + f.height / 2;
  el("text", { x: 12, y: mid, "text-anchor": "middle", stroke: "none", transform: `rotate(-90 12 ${mid})` }, g)
    .textContent = f.yUp ? "y (up)" : "y (down, as in the SVG)";
}

function pathD(f, segments) {
  const p0 = f.px(...segments[0].points[0]);
  const cmds = [`M ${p0[0]} ${p0[1]}`];
  for (const s of segments) {
    const p = s.points.map((q) => f.px(q[0], q[1]));
    if (s.type === "line") cmds.push(`L ${p[1][0]} ${p[1][1]}`);
    else if (s.type === "quadratic") cmds.push(`Q ${p[1][0]} ${p[1][1]} ${p[2][0]} ${p[2][1]}`);
    else cmds.push(`C ${p[1][0]} ${p[1][1]} ${p[2][0]} ${p[2][1]} ${p[3][0]} ${p[3][1]}`);
  }
  return cmds.join(" ");
}

function robotInfo(robot, props) {
  if (!props) return `${robot.id}: not planned yet`;
  const parts = [robot.id, props.status];
  if (props.status === "planned" && props.length !== null && props.length !== undefined) {
    parts.push(`length ${props.length.toFixed(2)}`);
  }
  if (props.reason) parts.push(reasonText(props.reason));
  if (props.blocked_by && props.blocked_by.length) parts.push(blockedText(props.blocked_by));
  if (props.success_class) parts.push(`class ${props.success_class}`);
  if (props.attempts !== undefined) parts.push(`attempts ${props.attempts} of ${props.attempt_budget}`);
  if (props.wave !== null && props.wave !== undefined) parts.push(`wave ${props.wave}`);
  if (props.min_turn_radius !== null && props.min_turn_radius !== undefined) {
    parts.push(`tightest turn radius ${props.min_turn_radius.toFixed(2)}`);
  }
  return parts.join(" · ");
}

function draw() {
  const svg = $("canvas");
  while (svg.firstChild) svg.removeChild(svg.firstChild);
  const f = makeFrame();
  const w = MARGIN.left + f.width + MARGIN.right;
  const h = MARGIN.top + f.height + MARGIN.bottom;
  svg.setAttribute("viewBox", `0 0 ${w} ${h}`);
  svg.setAttribute("width", w);
  svg.setAttribute("height", h);
  el("rect", { x: 0, y: 0, width: w, height: h, fill: "white" }, svg);
  drawAxes(svg, f);
  const o = state.outline;
  const clip = el("clipPath", { id: "plot-clip" }, el("defs", {}, svg));
  el("rect", { x: MARGIN.left, y: MARGIN.top, width: f.width, height: f.height }, clip);
  const plot = el("g", { id: "plot", "clip-path": "url(#plot-clip)" }, svg);
  if (o && o.bounds) {
    const [bx0, by0, bx1, by1] = o.bounds;
    const pts = [[bx0, by0], [bx1, by0], [bx1, by1], [bx0, by1]].map((p) => f.px(...p).join(",")).join(" ");
    el("polygon", { id: "bounds", points: pts, fill: "none", stroke: "#888", "stroke-dasharray": "6 3" }, plot);
  }
  const og = el("g", { id: "obstacles", fill: "#bdbdbd", stroke: "#666" }, plot);
  if (o) {
    for (const poly of o.obstacles) {
      el("polygon", { points: poly.map((p) => f.px(p[0], p[1]).join(",")).join(" ") }, og);
    }
  }
  const features = state.response ? state.response.features : [];
  const byId = new Map(features.map((ft) => [ft.id, ft.properties]));
  const colours = robotColours(state.robots.length);
  const req = state.requestBody || {};
  const radius = Number(req.robot_radius || 0);
  const halfSep = radius + Number(req.clearance || 0) / 2;
  const rg = el("g", { id: "robots-layer" }, plot);
  state.robots.forEach((robot, i) => {
    const props = byId.get(robot.id);
    const colour = colours[i];
    const planned = props && props.status === "planned" && props.segments;
    const g = el("g", { class: "robot " + (props ? props.status : "pending") }, rg);
    g.dataset.robot = robot.id;
    el("title", {}, g).textContent = robotInfo(robot, props);
    if (props && props.reference_path) {
      el("polyline", {
        class: "reference", points: props.reference_path.map((p) => f.px(p[0], p[1]).join(",")).join(" "),
        fill: "none", stroke: colour, "stroke-width": 1.2, "stroke-dasharray": "6 4", opacity: 0.6,
      }, g);
    }
    if (planned) {
      const d = pathD(f, props.segments);
      // Round caps and joins: the band is the disk swept along the path.
      if (halfSep > 0) {
        el("path", { class: "corridor", d, fill: "none", stroke: colour, "stroke-width": 2 * halfSep * f.scale,
          "stroke-linecap": "round", "stroke-linejoin": "round", opacity: 0.12 }, g);
      }
      if (radius > 0) {
        el("path", { class: "footprint", d, fill: "none", stroke: colour, "stroke-width": 2 * radius * f.scale,
          "stroke-linecap": "round", "stroke-linejoin": "round", opacity: 0.25 }, g);
      }
      el("path", { class: "route", d, fill: "none", stroke: colour, "stroke-width": 2.5 }, g);
    } else if (props) {
      const a = f.px(...robot.source), b = f.px(...robot.destination);
      el("line", { class: "straight", x1: a[0], y1: a[1], x2: b[0], y2: b[1], stroke: DISCARD,
        "stroke-width": 1.5, "stroke-dasharray": "2 3" }, g);
    } else {
      const a = f.px(...robot.source), b = f.px(...robot.destination);
      el("line", { class: "pending", x1: a[0], y1: a[1], x2: b[0], y2: b[1], stroke: colour,
        "stroke-width": 1, "stroke-dasharray": "1 4" }, g);
    }
    const [sx, sy] = f.px(...robot.source);
    const [dx, dy] = f.px(...robot.destination);
    el("circle", { class: "source", cx: sx, cy: sy, r: 5, fill: colour, stroke: "white" }, g);
    el("rect", { class: "destination", x: dx - 4.5, y: dy - 4.5, width: 9, height: 9, fill: colour, stroke: "white" }, g);
    g.addEventListener("mouseenter", () => highlight(robot, props, g));
    g.addEventListener("mouseleave", () => highlight(null));
  });
  drawLabels(plot, f);
  drawRobotsAt(plot, f, features, radius, colours);
  if (state.pending) {
    const [px, py] = f.px(...state.pending);
    el("circle", { id: "pending-source", cx: px, cy: py, r: 5, fill: "none", stroke: "#333", "stroke-width": 2 }, plot);
  }
  svg.__frame = f;
}

function overlaps(a, b) {
  return a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3];
}

// Label every source and destination in view with its robot's id: each label takes the
// first place round its point (nearest first) that stays in the plot and overlaps no
// label placed before it and no robot's marker; one placed away gets a leader line.
// Sources go first. A label with no place is left out (the tooltip names the robot).
function drawLabels(parent, f) {
  const layer = el("g", { id: "labels", "font-size": LABEL_SIZE }, parent);
  const area = [MARGIN.left, MARGIN.top, MARGIN.left + f.width, MARGIN.top + f.height];
  const ends = [];
  for (const key of ["source", "destination"]) {
    for (const robot of state.robots) {
      const [x, y] = f.px(...robot[key]);
      if (x >= area[0] && x <= area[2] && y >= area[1] && y <= area[3]) ends.push({ robot, key, x, y });
    }
  }
  const placed = ends.map((p) => [p.x - 5, p.y - 5, p.x + 5, p.y + 5]);
  const h = 1.25 * LABEL_SIZE;
  for (const p of ends) {
    const text = el("text", { class: "label" }, layer);
    text.textContent = p.robot.id;
    text.dataset.robot = p.robot.id;
    text.dataset.end = p.key;
    // the real width of the text as drawn, plus a pixel of room each side
    const w = text.getComputedTextLength() + 2;
    let box = null;
    search: for (const ring of LABEL_RINGS) {
      for (const [dx, dy] of LABEL_DIRECTIONS) {
        const x0 = dx > 0 ? p.x + ring : dx < 0 ? p.x - ring - w : p.x - w / 2;
        const y0 = dy > 0 ? p.y + ring : dy < 0 ? p.y - ring - h : p.y - h / 2;
        const b = [x0, y0, x0 + w, y0 + h];
        if (b[0] < area[0] || b[1] < area[1] || b[2] > area[2] || b[3] > area[3]) continue;
        if (placed.some((q) => overlaps(b, q))) continue;
        box = b;
        break search;
      }
    }
    if (!box) {
      text.remove();
      continue;
    }
    placed.push(box);
    text.setAttribute("x", box[0] + 1);
    text.setAttribute("y", box[3] - 0.25 * LABEL_SIZE);
    const nx = Math.min(Math.max(p.x, box[0]), box[2]), ny = Math.min(Math.max(p.y, box[1]), box[3]);
    if (Math.hypot(nx - p.x, ny - p.y) > LABEL_RINGS[0] * 1.5) {
      const line = el("line", { class: "leader", x1: p.x, y1: p.y, x2: nx, y2: ny, stroke: "#777", "stroke-width": 0.8 });
      line.dataset.robot = p.robot.id;
      layer.insertBefore(line, layer.firstChild);
    }
  }
}

// ----- time ---------------------------------------------------------------------------------

function timed() {
  const r = state.response;
  return Boolean(r && r.summary && typeof r.summary.makespan_s === "number" && r.summary.makespan_s > 0);
}

// Where a planned robot is at time t (s), on its drawn path, and whether it is holding:
// at its source before its start while it waits there, or where a hold stops it
// (properties.holds: {at, from_s, until_s}, times in s since the first start).
function positionAt(props, t) {
  const pts = props.geometry_coordinates;
  const times = props.times;
  if (!pts || !times || props.start_s === null || props.start_s === undefined) return null;
  // (arc length, time) along the drawn path, with each hold as a stop in it.
  const cum = [0];
  for (let k = 1; k < pts.length; k++) {
    cum.push(cum[k - 1] + Math.hypot(pts[k][0] - pts[k - 1][0], pts[k][1] - pts[k - 1][1]));
  }
  const scale = props.length && cum[cum.length - 1] > 0 ? cum[cum.length - 1] / props.length : 1;
  const st = cum.map((c, k) => [c, props.start_s + times[k]]);
  for (const h of props.holds || []) {
    const s = h.at * scale;
    st.push([s, h.from_s], [s, h.until_s]);
  }
  st.sort((a, b) => a[1] - b[1] || a[0] - b[0]);
  let s;
  let holding = false;
  if (t <= st[0][1]) {
    s = 0;
    holding = t > 0 && Boolean(props.waits && props.waits.length);
  } else if (t >= st[st.length - 1][1]) {
    s = cum[cum.length - 1];
  } else {
    let k = 1;
    while (st[k][1] < t) k++;
    const [s0, t0] = st[k - 1], [s1, t1] = st[k];
    s = t1 > t0 ? s0 + ((t - t0) / (t1 - t0)) * (s1 - s0) : s1;
    holding = s1 === s0 && t1 > t0;
  }
  let k = 1;
  while (k < cum.length - 1 && cum[k] < s) k++;
  const seg = cum[k] - cum[k - 1];
  const u = seg > 0 ? Math.min(1, Math.max(0, (s - cum[k - 1]) / seg)) : 0;
  const a = pts[k - 1], b = pts[k];
  return { xy: [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])], holding };
}

function drawRobotsAt(svg, f, features, radius, colours) {
  const clock = $("clock");
  if (!timed()) {
    clock.hidden = true;
    return;
  }
  clock.hidden = false;
  const makespan = state.response.summary.makespan_s;
  $("time").max = makespan;
  state.t = Math.min(state.t, makespan);
  $("time").value = state.t;
  $("time-label").textContent = `t = ${state.t.toFixed(1)} s of ${makespan.toFixed(1)} s`;
  const layer = el("g", { id: "moving" }, svg);
  const r = Math.max(5, radius * f.scale);
  const index = new Map(state.robots.map((r, i) => [r.id, i]));
  features.forEach((ft) => {
    const props = ft.properties;
    if (props.status !== "planned" || !ft.geometry) return;
    props.geometry_coordinates = ft.geometry.coordinates;
    const at = positionAt(props, state.t);
    if (!at) return;
    const [x, y] = f.px(at.xy[0], at.xy[1]);
    const colour = colours[index.get(ft.id)] || DISCARD;
    const c = el("circle", { class: at.holding ? "robot-now holding" : "robot-now", cx: x, cy: y, r,
      fill: at.holding ? "white" : colour, stroke: colour, "stroke-width": 2 }, layer);
    if (at.holding) c.setAttribute("stroke-dasharray", "3 2");
    c.dataset.robot = ft.id;
  });
}

function setTime(t) {
  state.t = t;
  draw();
}

function togglePlay() {
  if (state.playing) {
    cancelAnimationFrame(state.playing);
    state.playing = null;
    $("play").textContent = "Play";
    return;
  }
  const makespan = state.response.summary.makespan_s;
  if (state.t >= makespan) state.t = 0;
  // The whole schedule in about 20 s of wall time.
  const rate = makespan / 20;
  let last = performance.now();
  $("play").textContent = "Pause";
  const step = (now) => {
    setTime(Math.min(makespan, state.t + ((now - last) / 1000) * rate));
    last = now;
    if (state.t < makespan && state.playing) state.playing = requestAnimationFrame(step);
    else togglePlay();
  };
  state.playing = requestAnimationFrame(step);
}

function highlight(robot, props, group) {
  for (const g of document.querySelectorAll("#robots-layer .robot")) {
    g.classList.toggle("highlight", g === group);
    g.classList.toggle("dim", Boolean(group) && g !== group);
  }
  $("info").textContent = robot ? robotInfo(robot, props) : "Hover a robot to see its length, class and attempts.";
}

// ----- the lists ---------------------------------------------------------------------------

function renderRobots() {
  const list = $("robots");
  while (list.firstChild) list.removeChild(list.firstChild);
  const colours = robotColours(state.robots.length);
  const byId = new Map((state.response ? state.response.features : []).map((ft) => [ft.id, ft.properties || {}]));
  state.robots.forEach((r, i) => {
    const li = document.createElement("li");
    li.dataset.robot = r.id;
    const swatch = document.createElement("i");
    swatch.className = "swatch";
    swatch.style.background = colours[i];
    const text = document.createElement("span");
    text.textContent = `${r.id}: (${round(r.source[0])}, ${round(r.source[1])}) → (${round(r.destination[0])}, ${round(r.destination[1])})`;
    li.append(swatch, text);
    const props = byId.get(r.id);
    if (props) {
      const what = document.createElement("span");
      what.className = "wave";
      what.textContent = Number.isInteger(props.wave) ? ` · wave ${props.wave}` : ` · ${props.status}`;
      li.appendChild(what);
    }
    const del = document.createElement("button");
    del.type = "button";
    del.textContent = "×";
    del.title = "remove this robot";
    del.addEventListener("click", () => {
      state.robots.splice(i, 1);
      state.response = null;
      refresh();
    });
    li.appendChild(del);
    list.appendChild(li);
  });
  $("placing").textContent = state.pending
    ? "Source placed: now click its destination."
    : `${state.robots.length} robot${state.robots.length === 1 ? "" : "s"}. Click to place a source.`;
}

function renderSummary() {
  const r = state.response;
  const summary = $("summary");
  const list = $("discarded");
  while (list.firstChild) list.removeChild(list.firstChild);
  if (!r) {
    summary.textContent = state.outline ? `Map: ${state.mapName}. Place robots, then plan.` : "Load a map to start.";
    const li = document.createElement("li");
    li.className = "none";
    li.textContent = "none yet";
    list.appendChild(li);
    return;
  }
  const s = r.summary;
  const parts = [`${s.planned} / ${s.robots} planned`, s.verified ? "verified" : "NOT verified"];
  if (s.strategy) parts.push(`strategy ${s.strategy}`);
  if (s.order) parts.push(`order ${s.order}`);
  if (s.waves !== undefined && s.waves !== null) parts.push(`${s.waves} wave${s.waves === 1 ? "" : "s"}`);
  summary.textContent = parts.join(" · ");
  summary.dataset.planned = s.planned;
  const gone = r.features.filter((ft) => ft.properties.status === "discarded");
  if (!gone.length) {
    const li = document.createElement("li");
    li.className = "none";
    li.textContent = "none: every robot was planned";
    list.appendChild(li);
  }
  for (const ft of gone) {
    const li = document.createElement("li");
    const id = document.createElement("span");
    id.className = "rid";
    id.textContent = ft.id;
    const why = document.createElement("span");
    why.className = "why";
    const blocker = blockedText(ft.properties.blocked_by);
    why.textContent = ": " + reasonText(ft.properties.reason) + (blocker ? "; " + blocker : "");
    li.append(id, why);
    list.appendChild(li);
  }
}

function refresh() {
  renderRobots();
  renderSummary();
  draw();
  const have = Boolean(state.response);
  $("download-response").disabled = !have;
  $("download-svg").disabled = !have;
  $("download-vda").disabled = !have;
}

// ----- loading ------------------------------------------------------------------------------

function mapFromText(text, name) {
  const trimmed = text.trim();
  if (!trimmed.startsWith("{")) return { map: { svg: text } };
  const data = JSON.parse(trimmed);
  if (data.map && data.robots) return { map: data.map, request: data };
  if (data.map) return { map: data.map };
  return { map: data };
}

async function loadMap(map, name) {
  showError("");
  const resp = await fetch("/map", {
    method: "POST",
    headers: headers({ "Content-Type": "application/json" }),
    body: JSON.stringify({ map }),
  });
  if (!resp.ok) {
    showError(`The map ${name} could not be read.\n` + (await problemText(resp)));
    return false;
  }
  state.outline = await resp.json();
  state.view = null;
  state.map = map;
  state.mapName = name;
  state.response = null;
  const n = state.outline.obstacles.length;
  $("map-status").textContent = `${name}: ${n} obstacle${n === 1 ? "" : "s"}, drawn ${state.outline.y_up ? "y up" : "y down (as in the SVG)"}.`;
  refresh();
  return true;
}

function applyRequest(req) {
  state.robots = (req.robots || []).map((r) => ({ id: String(r.id), source: r.source, destination: r.destination }));
  state.pending = null;
  for (const k of ["turning_radius", "robot_radius", "clearance", "max_attempts"]) {
    if (req[k] !== undefined) $(k).value = req[k];
  }
  for (const k of ["smoothing", "strategy"]) if (req[k]) $(k).value = req[k];
  $("order").value = req.order || "";
  $("waves").checked = Boolean(req.waves);
  state.extra = {};
  for (const [k, v] of Object.entries(req)) if (!FORM_FIELDS.includes(k)) state.extra[k] = v;
  $("timing").checked = Boolean(req.motion);
  for (const k of MOTION_FIELDS) {
    const v = req.motion && req.motion[k];
    $("motion-" + k).value = v === undefined || v === null ? "" : v;
  }
  if (!req.motion) {
    $("motion-max_speed").value = DEFAULT_MOTION.max_speed;
    $("motion-max_accel").value = DEFAULT_MOTION.max_accel;
  }
  showMotion();
  state.view = null;
}

function showMotion() {
  $("motion").hidden = !$("timing").checked;
}

// The motion sent: the loaded request's motion, with every field the form shows as the
// form has it (a blank field is left out: the service's default).
function motionFromForm() {
  const motion = { ...(state.extra.motion || {}) };
  for (const k of MOTION_FIELDS) {
    const text = $("motion-" + k).value.trim();
    if (text === "") delete motion[k];
    else motion[k] = Number(text);
  }
  return motion;
}

async function readFile(file) {
  return await file.text();
}

async function onMapFile(file) {
  try {
    const parsed = mapFromText(await readFile(file), file.name);
    if (await loadMap(parsed.map, file.name) && parsed.request) {
      applyRequest(parsed.request);
      refresh();
    }
  } catch (err) {
    showError(`${file.name}: ${err.message}`);
  }
}

async function onRequestFile(file) {
  try {
    const req = JSON.parse(await readFile(file));
    if (req.map && !(await loadMap(req.map, file.name))) return;
    applyRequest(req);
    state.response = null;
    refresh();
  } catch (err) {
    showError(`${file.name}: ${err.message}`);
  }
}

function nextId() {
  const used = new Set(state.robots.map((r) => r.id));
  let i = state.robots.length + 1;
  while (used.has(`r${i}`)) i += 1;
  return `r${i}`;
}

function onCanvasClick(event) {
  if (state.dragged) {
    state.dragged = false;  // the end of a pan, not a click
    return;
  }
  if (!state.outline) {
    showError("Load a map first.");
    return;
  }
  const svg = $("canvas");
  const pt = svg.createSVGPoint();
  pt.x = event.clientX;
  pt.y = event.clientY;
  const local = pt.matrixTransform(svg.getScreenCTM().inverse());
  // A click is as precise as a pixel: keep the digits that mean something.
  const f = svg.__frame;
  const q = Math.pow(10, Math.floor(Math.log10(Math.max(f.e.x1 - f.e.x0, f.e.y1 - f.e.y0) / 1000)));
  const digits = Math.max(0, -Math.round(Math.log10(q)));
  const p = f.map(local.x, local.y).map((v) => Number((Math.round(v / q) * q).toFixed(digits)));
  if (!state.pending) {
    state.pending = p;
  } else {
    state.robots.push({ id: nextId(), source: state.pending, destination: p });
    state.pending = null;
  }
  state.response = null;
  showError("");
  refresh();
}

// ----- zoom and pan -----------------------------------------------------------------------

function svgPoint(event) {
  const svg = $("canvas");
  const pt = svg.createSVGPoint();
  pt.x = event.clientX;
  pt.y = event.clientY;
  return pt.matrixTransform(svg.getScreenCTM().inverse());
}

// Zoom by `factor` (> 1 zooms in) round the map point under (u, v), in the canvas's pixels.
function zoomAt(u, v, factor) {
  const f = $("canvas").__frame;
  if (!f) return;
  const [mx, my] = f.map(u, v);
  const e = f.e;
  state.view = {
    x0: mx - (mx - e.x0) / factor, x1: mx + (e.x1 - mx) / factor,
    y0: my - (my - e.y0) / factor, y1: my + (e.y1 - my) / factor,
  };
  draw();
}

function onWheel(event) {
  if (!state.outline) return;
  event.preventDefault();
  const local = svgPoint(event);
  zoomAt(local.x, local.y, Math.pow(1.0015, -event.deltaY));
}

function onPointerDown(event) {
  if (event.button !== 0 || !state.outline) return;
  const start = svgPoint(event);
  const e0 = { ...$("canvas").__frame.e };
  const scale = $("canvas").__frame.scale;
  const yUp = $("canvas").__frame.yUp;
  let moved = false;
  const move = (ev) => {
    const now = svgPoint(ev);
    const du = now.x - start.x, dv = now.y - start.y;
    if (!moved && Math.hypot(du, dv) < 4) return;
    moved = true;
    const dx = du / scale, dy = (yUp ? -dv : dv) / scale;
    state.view = { x0: e0.x0 - dx, x1: e0.x1 - dx, y0: e0.y0 - dy, y1: e0.y1 - dy };
    draw();
  };
  const up = () => {
    window.removeEventListener("pointermove", move);
    window.removeEventListener("pointerup", up);
    state.dragged = moved;
  };
  window.addEventListener("pointermove", move);
  window.addEventListener("pointerup", up);
}

function zoomCentre(factor) {
  const f = $("canvas").__frame;
  if (f) zoomAt(MARGIN.left + f.width / 2, MARGIN.top + f.height / 2, factor);
}

function fitView() {
  state.view = null;
  draw();
}

// ----- planning -----------------------------------------------------------------------------

function numberField(id) {
  const v = Number($(id).value);
  return Number.isFinite(v) ? v : 0;
}

function buildRequest() {
  const req = {
    map: state.map,
    robots: state.robots.map((r) => ({ id: r.id, source: r.source, destination: r.destination })),
    turning_radius: numberField("turning_radius"),
    robot_radius: numberField("robot_radius"),
    clearance: numberField("clearance"),
    max_attempts: Math.max(1, Math.round(numberField("max_attempts"))),
    smoothing: $("smoothing").value,
    strategy: $("strategy").value,
    waves: $("waves").checked,
  };
  if ($("order").value) req.order = $("order").value;
  const extra = { ...state.extra };
  if ($("timing").checked) extra.motion = motionFromForm();
  else delete extra.motion;
  return { ...extra, ...req };
}

async function plan() {
  showError("");
  if (!state.map) return showError("Load a map first.");
  if (!state.robots.length) return showError("Place at least one robot (click a source, then its destination).");
  const body = buildRequest();
  $("plan").disabled = true;
  $("summary").textContent = "Planning…";
  try {
    const resp = await fetch("/plan", {
      method: "POST",
      headers: headers({ "Content-Type": "application/json", Accept: "application/geo+json" }),
      body: JSON.stringify(body),
    });
    if (!resp.ok) {
      state.response = null;
      showError(await problemText(resp));
    } else {
      state.response = await resp.json();
      state.t = 0;
      state.requestBody = body;
    }
  } catch (err) {
    showError(`The service did not answer: ${err.message}`);
  } finally {
    $("plan").disabled = false;
    refresh();
  }
}

function save(name, blob) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
}

async function downloadFrom(path, accept, name) {
  showError("");
  const resp = await fetch(path, {
    method: "POST",
    headers: headers({ "Content-Type": "application/json", Accept: accept }),
    body: JSON.stringify(state.requestBody),
  });
  if (!resp.ok) return showError(await problemText(resp));
  save(name, await resp.blob());
}

async function probeVda5050() {
  // The VDA 5050 button shows only when this service has that route.
  try {
    const resp = await fetch("/openapi.json", { headers: headers() });
    if (!resp.ok) return;
    const doc = await resp.json();
    state.vda5050 = Boolean(doc.paths && doc.paths["/plan/vda5050"]);
    $("download-vda").hidden = !state.vda5050;
  } catch (err) {
    // no document: no button
  }
}

function setup() {
  $("map-file").addEventListener("change", (e) => e.target.files[0] && onMapFile(e.target.files[0]));
  $("request-file").addEventListener("change", (e) => e.target.files[0] && onRequestFile(e.target.files[0]));
  const drop = $("drop");
  drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
  drop.addEventListener("dragleave", () => drop.classList.remove("over"));
  drop.addEventListener("drop", (e) => {
    e.preventDefault();
    drop.classList.remove("over");
    if (e.dataTransfer.files[0]) onMapFile(e.dataTransfer.files[0]);
  });
  $("canvas").addEventListener("click", onCanvasClick);
  $("canvas").addEventListener("wheel", onWheel, { passive: false });
  $("canvas").addEventListener("pointerdown", onPointerDown);
  $("fit").addEventListener("click", fitView);
  $("zoom-in").addEventListener("click", () => zoomCentre(1.5));
  $("zoom-out").addEventListener("click", () => zoomCentre(1 / 1.5));
  $("timing").addEventListener("change", showMotion);
  $("clear-robots").addEventListener("click", () => {
    state.robots = [];
    state.pending = null;
    state.response = null;
    refresh();
  });
  $("time").addEventListener("input", () => setTime(Number($("time").value)));
  $("play").addEventListener("click", togglePlay);
  $("plan").addEventListener("click", plan);
  $("download-response").addEventListener("click", () =>
    save("plan.geojson", new Blob([JSON.stringify(state.response, null, 2) + "\n"], { type: "application/geo+json" })));
  $("download-svg").addEventListener("click", () => downloadFrom("/plan", "image/svg+xml", "plan.svg"));
  $("download-vda").addEventListener("click", () => downloadFrom("/plan/vda5050", "application/json", "vda5050-orders.json"));
  probeVda5050();
  refresh();
}

document.addEventListener("DOMContentLoaded", setup);
