// uavplan web client: plain JavaScript, no framework, no build step.
//
// Flow: GET /v1/scenarios → choose or paste a scenario → POST /v1/plans (202 {id, status, links})
// → EventSource /v1/plans/{id}/events (queued, started, progress…, then succeeded | failed |
// cancelled) → draw the continuation live, then the final trajectory, angles and statistics.
//
// For automated browser tests: <body data-state> is "idle", "submitting", "running", then
// "done" (plan succeeded) or "error" (API error, invalid input, plan failed or cancelled);
// <body data-outcome> is "succeeded", "failed", "cancelled" or "api-error". The final flight
// time is the text of #flight-time: the API's number as JavaScript prints it (shortest
// round-trip form, the same digits as the JSON), padded to 6 significant digits if shorter.
//
// Once a job has finished, #exports shows links to its downloads (plot.svg for any finished
// job; trajectory.csv, trajectory.geojson and mission.plan — the last needs the scenario's
// origin — for a succeeded one; unavailable ones are marked class="unavailable" with the reason
// as title). While a job runs, #cancel sends DELETE /v1/plans/{id}.
//
// Geographic scenarios ("frame": "wgs84" positions, or "geofences" in lon/lat) are drawn in local
// east-north-up metres at the scenario's origin (default its start), as the planner plans them;
// each geofence as the polygon(s)/circle the user sent, its fitted ellipse dashed over it once
// the result has arrived (svg .geofence, .geofence-buffer, .fitted).
//
// Deep link: ?scenario=<bundled name>&strategy=<simultaneous|sequential|global>&run=1 selects
// and (with run=1) submits at load.
"use strict";

(function () {
  const SVGNS = "http://www.w3.org/2000/svg";
  const API = "/v1";
  const TERMINAL = ["succeeded", "failed", "cancelled"];

  const $ = (id) => document.getElementById(id);
  const ui = {
    select: $("scenario-select"),
    note: $("scenario-note"),
    json: $("scenario-json"),
    strategy: $("strategy"),
    submit: $("submit"),
    download: $("download"),
    cancel: $("cancel"),
    exports: $("exports"),
    exportLinks: Array.from(document.querySelectorAll("#exports a[data-export]")),
    badge: $("status-badge"),
    jobId: $("job-id"),
    error: $("error"),
    top: $("plot-top"),
    subtitle: $("view-subtitle"),
    info: $("progress-info"),
    obstacleBody: document.querySelector("#obstacle-table tbody"),
    results: $("results"),
    flightTime: $("flight-time"),
    flightTimeUnit: $("flight-time-unit"),
    failure: $("failure"),
    angles: $("plot-angles"),
    profile: $("plot-profile"),
    statsBody: document.querySelector("#stats-table tbody"),
    windSpeed: $("wind-speed"),
    windFrom: $("wind-from"),
    windStill: $("wind-still"),
    windNote: $("wind-note"),
    windSpeedUnit: $("wind-speed-unit"),
    windSummary: $("wind-summary"),
  };

  const state = {
    scenarios: [],
    scenario: null, // the scenario object submitted
    source: null, // EventSource
    jobId: null,
    links: null,
    finished: false,
    pending: null, // latest progress awaiting a frame
    frame: 0,
    view: null, // top-view plot (axes) of the current scenario
    local: null, // the scenario's geometry in the top view's local frame (localScene)
    fitted: null, // the current result's `geofences` (fitted ellipses), once it has arrived
    extra: [], // points (beyond the scenario) the top view must contain
    result: null,
    streamErrors: 0,
  };

  // ------------------------------------------------------------------ formatting

  function sigDigits(s) {
    const m = String(s).toLowerCase().split("e")[0].replace("-", "").replace(".", "");
    return m.replace(/^0+/, "").length;
  }

  /** The API number as printed by JS (same digits as the JSON), ≥ 6 significant digits. */
  function formatFlightTime(v) {
    if (typeof v !== "number" || !isFinite(v)) return "n/a";
    const s = String(v);
    return sigDigits(s) >= 6 ? s : v.toPrecision(6);
  }

  function fmt(v, digits) {
    if (v === null || v === undefined) return "—";
    if (typeof v !== "number") return String(v);
    if (!isFinite(v)) return String(v);
    if (v !== 0 && (Math.abs(v) >= 1e6 || Math.abs(v) < 1e-4)) return v.toExponential((digits || 6) - 1);
    return Number(v.toPrecision(digits || 6)).toString();
  }

  function setState(s, outcome) {
    document.body.dataset.state = s;
    if (outcome) document.body.dataset.outcome = outcome;
    else delete document.body.dataset.outcome;
    ui.badge.textContent = outcome || s;
    ui.badge.className = "badge " + (outcome || s);
    ui.submit.disabled = s === "submitting" || s === "running";
    ui.cancel.hidden = s !== "running";
    ui.cancel.disabled = false;
  }

  function showError(msg) {
    ui.error.textContent = msg;
    ui.error.hidden = false;
  }

  function clearError() {
    ui.error.textContent = "";
    ui.error.hidden = true;
  }

  /** Human text of an API error body: a problem document {code, detail, field}, the legacy
   *  {"error": {code, message, field}}, or anything else. */
  function apiErrorText(status, body) {
    if (body && typeof body === "object" && (body.detail || body.error)) {
      const e = body.error || {};
      const code = body.code || e.code;
      const field = body.field || e.field;
      let s = (code ? code + ": " : "") + (body.detail || e.message || "request failed");
      if (field) s += " (field: " + field + ")";
      return s;
    }
    if (typeof body === "string" && body.trim()) return "HTTP " + status + ": " + body.trim().slice(0, 500);
    return "HTTP " + status;
  }

  async function fetchJson(url, options) {
    let resp;
    try {
      resp = await fetch(url, options);
    } catch (e) {
      throw new Error("network error: " + e.message);
    }
    const text = await resp.text();
    let body = text;
    try {
      body = text ? JSON.parse(text) : null;
    } catch (_) {
      /* not JSON */
    }
    if (!resp.ok) throw new Error(apiErrorText(resp.status, body));
    return body;
  }

  // ------------------------------------------------------------------ SVG plotting

  function el(tag, attrs, parent, text) {
    const e = document.createElementNS(SVGNS, tag);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }

  function clear(node) {
    while (node.firstChild) node.removeChild(node.firstChild);
  }

  function niceTicks(lo, hi, target) {
    const span = hi - lo;
    if (!(span > 0) || !isFinite(span)) return { ticks: [lo], decimals: 2 };
    const raw = span / target;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || 10 * mag;
    const decimals = Math.max(0, -Math.floor(Math.log10(step)));
    const ticks = [];
    for (let i = Math.ceil(lo / step); i <= Math.floor(hi / step); i++) ticks.push(i * step);
    return { ticks, decimals: Math.min(decimals, 10) };
  }

  /**
   * Axes in an SVG with a viewBox: box = {x, y, w, h} in viewBox units; xlim/ylim data ranges.
   * Data y points up. Returns {x(v), y(v), sx (px per unit along x), layer(name)}.
   */
  function axes(svg, box, xlim, ylim, opts) {
    opts = opts || {};
    const mx = (v) => box.x + ((v - xlim[0]) / (xlim[1] - xlim[0])) * box.w;
    const my = (v) => box.y + box.h - ((v - ylim[0]) / (ylim[1] - ylim[0])) * box.h;
    const g = el("g", { class: "axes" }, svg);
    const xt = niceTicks(xlim[0], xlim[1], 6);
    for (const v of xt.ticks) {
      const p = mx(v);
      el("line", { class: "grid", x1: p, y1: box.y, x2: p, y2: box.y + box.h }, g);
      el("text", { class: "ticklabel", x: p, y: box.y + box.h + 16, "text-anchor": "middle" }, g, v.toFixed(xt.decimals));
    }
    const ny = niceTicks(ylim[0], ylim[1], 6);
    const yticks = opts.yticks || ny.ticks.map((v) => ({ v, label: v.toFixed(ny.decimals) }));
    for (const t of yticks) {
      const p = my(t.v);
      el("line", { class: "grid", x1: box.x, y1: p, x2: box.x + box.w, y2: p }, g);
      el("text", { class: "ticklabel", x: box.x - 6, y: p + 4, "text-anchor": "end" }, g, t.label);
    }
    el("rect", { class: "frame", x: box.x, y: box.y, width: box.w, height: box.h }, g);
    if (opts.xlabel) el("text", { class: "axislabel", x: box.x + box.w / 2, y: box.y + box.h + 34, "text-anchor": "middle" }, g, opts.xlabel);
    if (opts.ylabel) {
      const lx = box.x - 44, ly = box.y + box.h / 2;
      el("text", { class: "axislabel", x: lx, y: ly, "text-anchor": "middle", transform: "rotate(-90 " + lx + " " + ly + ")" }, g, opts.ylabel);
    }
    const clipId = "clip-" + svg.id;
    const defs = el("defs", {}, svg);
    const cp = el("clipPath", { id: clipId }, defs);
    el("rect", { x: box.x, y: box.y, width: box.w, height: box.h }, cp);
    const content = el("g", { "clip-path": "url(#" + clipId + ")" }, svg);
    const layers = {};
    return {
      x: mx,
      y: my,
      xlim,
      ylim,
      sx: box.w / (xlim[1] - xlim[0]),
      layer(name) {
        if (!layers[name]) layers[name] = el("g", { class: "layer-" + name }, content);
        return layers[name];
      },
    };
  }

  function pointsAttr(pts) {
    return pts.map((p) => p[0].toFixed(2) + "," + p[1].toFixed(2)).join(" ");
  }

  function obstacleXY(ob) {
    const c = ob.center || [0, 0];
    const a = ob.semi_axes || [1, 1];
    return { cx: c[0], cy: c[1], a: a[0], b: a[1], rot: ob.type === "ellipsoid" ? 0 : ob.rotation || 0 };
  }

  function geographic(sc) {
    return !!(sc && (sc.origin || sc.frame === "wgs84"));
  }

  function unit(sc) {
    return geographic(sc) ? "m" : "length units";
  }

  function timeUnit(sc) {
    return geographic(sc) ? "s" : "time units";
  }

  // ------------------------------------------------------------------ geodesy

  // WGS84 → local east-north-up at an origin, the same exact ECEF → ENU maths as src/geodesy.rs
  // (no flat-earth shortcut), so the drawing matches the planner's frame to rounding.
  const WGS84_A = 6378137.0;
  const WGS84_F = 1 / 298.257223563;
  const WGS84_E2 = WGS84_F * (2 - WGS84_F);

  function ecef(lat, lon, alt) {
    const phi = (lat * Math.PI) / 180, lam = (lon * Math.PI) / 180;
    const sp = Math.sin(phi), cp = Math.cos(phi), sl = Math.sin(lam), cl = Math.cos(lam);
    const n = WGS84_A / Math.sqrt(1 - WGS84_E2 * sp * sp);
    return [(n + alt) * cp * cl, (n + alt) * cp * sl, (n * (1 - WGS84_E2) + alt) * sp];
  }

  /** [e, n, u] metres of (lon, lat, alt) around origin {lat, lon, alt}. */
  function enu(origin, lon, lat, alt) {
    const o = ecef(origin.lat, origin.lon, origin.alt || 0);
    const p = ecef(lat, lon, alt);
    const phi = (origin.lat * Math.PI) / 180, lam = (origin.lon * Math.PI) / 180;
    const sp = Math.sin(phi), cp = Math.cos(phi), sl = Math.sin(lam), cl = Math.cos(lam);
    const dx = p[0] - o[0], dy = p[1] - o[1], dz = p[2] - o[2];
    return [-sl * dx + cl * dy, -sp * cl * dx - sp * sl * dy + cp * dz, cp * cl * dx + cp * sl * dy + sp * dz];
  }

  /** The planner's origin: `origin`, else (wgs84) the start at its altitude or 0, else null. */
  function originOf(sc) {
    if (sc.origin && isFinite(sc.origin.lat) && isFinite(sc.origin.lon)) {
      return { lat: sc.origin.lat, lon: sc.origin.lon, alt: sc.origin.alt || 0 };
    }
    if (sc.frame === "wgs84" && Array.isArray(sc.start)) return { lon: sc.start[0], lat: sc.start[1], alt: sc.start[2] || 0 };
    return null;
  }

  /** A geofence feature's shapes in local metres: [{feature, part, name, rings | circle, buffer}]. */
  function fenceShapes(sc, origin) {
    const out = [];
    const feats = (sc.geofences && Array.isArray(sc.geofences.features) && sc.geofences.features) || [];
    const local = (c) => enu(origin, c[0], c[1], origin.alt).slice(0, 2);
    feats.forEach((f, i) => {
      const g = (f && f.geometry) || {};
      const props = (f && f.properties) || {};
      const base = { feature: i, name: props.name || "geofence " + i, buffer: Number(props.buffer_m) || 0 };
      if (g.type === "Polygon") out.push(Object.assign({ part: 0, rings: g.coordinates.map((r) => r.map(local)) }, base));
      else if (g.type === "MultiPolygon") {
        g.coordinates.forEach((poly, j) => out.push(Object.assign({ part: j, rings: poly.map((r) => r.map(local)) }, base)));
      } else if (g.type === "Point") {
        out.push(Object.assign({ part: 0, circle: { c: local(g.coordinates), r: Number(props.radius_m) || 0 } }, base));
      }
    });
    return out;
  }

  /**
   * The scenario's geometry as the top view draws it: local metres. For a local-frame scenario
   * start, goal and obstacles are as given; a wgs84 one's are converted; geofences always.
   */
  function localScene(sc) {
    const origin = originOf(sc);
    const L = { start: sc.start, goal: sc.goal, waypoints: sc.waypoints || [], obstacles: sc.obstacles || [], fences: [], origin };
    if (!origin) return L;
    if (sc.frame === "wgs84") {
      const pos = (p) => enu(origin, p[0], p[1], p.length > 2 ? p[2] : origin.alt).slice(0, p.length);
      L.start = pos(sc.start);
      L.goal = pos(sc.goal);
      L.waypoints = L.waypoints.map(pos);
      L.obstacles = L.obstacles.map((ob) => Object.assign({}, ob, { center: pos(ob.center) }));
    }
    L.fences = fenceShapes(sc, origin);
    return L;
  }

  /** A trajectory point's position in the local frame (wgs84 results carry `local_position`). */
  function localPos(p) {
    return p.local_position || p.position;
  }

  /** Set up the top view for a scenario: equal-scale axes around everything at full size. */
  function setupTopView(sc, extra) {
    clear(ui.top);
    const L = localScene(sc);
    state.local = L;
    let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
    const add = (x, y) => {
      if (isFinite(x) && isFinite(y)) {
        xmin = Math.min(xmin, x); xmax = Math.max(xmax, x);
        ymin = Math.min(ymin, y); ymax = Math.max(ymax, y);
      }
    };
    add(L.start[0], L.start[1]);
    add(L.goal[0], L.goal[1]);
    for (const p of L.waypoints) add(p[0], p[1]);
    for (const p of extra || []) add(p[0], p[1]);
    for (const f of L.fences) {
      const grow = f.buffer + (f.circle ? f.circle.r : 0);
      const pts = f.circle ? [f.circle.c] : f.rings[0] || [];
      for (const p of pts) { add(p[0] - grow, p[1] - grow); add(p[0] + grow, p[1] + grow); }
    }
    for (const ob of L.obstacles) {
      const o = obstacleXY(ob);
      const c = Math.cos(o.rot), s = Math.sin(o.rot);
      const hx = Math.hypot(o.a * c, o.b * s), hy = Math.hypot(o.a * s, o.b * c);
      add(o.cx - hx, o.cy - hy);
      add(o.cx + hx, o.cy + hy);
    }
    if (!(xmin <= xmax)) { xmin = 0; xmax = 1; ymin = 0; ymax = 1; }
    const ext = Math.max(xmax - xmin, ymax - ymin) * 1.12 || 1;
    const cx = (xmin + xmax) / 2, cy = (ymin + ymax) / 2;
    const box = { x: 70, y: 16, w: 500, h: 500 };
    const u = unit(sc);
    state.view = axes(ui.top, box, [cx - ext / 2, cx + ext / 2], [cy - ext / 2, cy + ext / 2], {
      xlabel: "x [" + u + "]",
      ylabel: "y [" + u + "]",
    });
    // Layers in drawing order.
    ["wind", "geofences", "full", "obstacles", "fitted", "alternatives", "path", "markers"].forEach((n) => state.view.layer(n));
    drawWind(sc, L);
    drawGeofences(L);
    drawFitted(L, state.fitted);
    if (L.fences.length) {
      // Legend under the axes: the shape as sent, and its fitted (planned-around) ellipse.
      const lg = el("g", { class: "legend" }, ui.top);
      el("rect", { class: "key-geofence", x: 72, y: 540, width: 18, height: 10 }, lg);
      el("text", { class: "ticklabel", x: 95, y: 549 }, lg, "geofence as sent");
      el("ellipse", { class: "key-fitted", cx: 205, cy: 545, rx: 11, ry: 6 }, lg);
      el("text", { class: "ticklabel", x: 222, y: 549 }, lg, "fitted ellipse");
    }
    drawObstacles(L, null, true);
    drawObstacles(L, L.obstacles.map(() => 0), false);
    const v = state.view, m = v.layer("markers");
    el("circle", { class: "start", cx: v.x(L.start[0]), cy: v.y(L.start[1]), r: 6 }, m);
    L.waypoints.forEach((p, i) => el("circle", { class: "waypoint", "data-index": i, cx: v.x(p[0]), cy: v.y(p[1]), r: 4.5 }, m));
    const gx = v.x(L.goal[0]), gy = v.y(L.goal[1]);
    el("rect", { class: "goal", x: gx - 6, y: gy - 6, width: 12, height: 12, transform: "rotate(45 " + gx + " " + gy + ")" }, m);
    ui.subtitle.textContent = (sc.name ? sc.name + " · " : "") + sc.start.length + "D · " + (sc.obstacles || []).length + " obstacles" +
      (L.waypoints.length ? " · " + L.waypoints.length + " waypoints" : "") +
      (L.fences.length ? " · " + L.fences.length + " geofence shapes (local ENU metres)" : "");
  }

  /** Re-frame the top view when points leave it (a wide detour); keeps the current drawing. */
  function ensureInView(points) {
    const v = state.view;
    if (!v || !points) return;
    const out = points.some((p) => p[0] < v.xlim[0] || p[0] > v.xlim[1] || p[1] < v.ylim[0] || p[1] > v.ylim[1]);
    if (out) {
      state.extra = (state.extra || []).concat(points);
      setupTopView(state.scenario, state.extra);
    }
  }

  // ------------------------------------------------------------------ wind

  /** Arrows per side of the top view in a uniform wind; a grid's nodes are thinned to about this. */
  const WIND_LATTICE = 12;

  /** The scenario's horizontal wind: null (none, or zero: still air), {uniform: [wx, wy]} or {grid}. */
  function windOf(sc) {
    const w = sc && sc.wind;
    if (!w || typeof w !== "object") return null;
    if (w.grid && typeof w.grid === "object") return { grid: w.grid };
    let v = null;
    if (Array.isArray(w.velocity)) v = [Number(w.velocity[0]) || 0, Number(w.velocity[1]) || 0];
    else if (isFinite(w.speed) && isFinite(w.from_deg)) {
      const r = (w.from_deg * Math.PI) / 180;
      v = [-w.speed * Math.sin(r), -w.speed * Math.cos(r)];
    }
    return v && (v[0] || v[1]) ? { uniform: v } : null;
  }

  /** The direction a wind [wx, wy] blows from, degrees clockwise from north, in [0, 360). */
  function fromDeg(v) {
    const d = (Math.atan2(-v[0], -v[1]) * 180) / Math.PI;
    return (d + 360) % 360;
  }

  /** A wind speed in the scenario's units, for text. */
  function windSpeedText(sc, s) {
    return fmt(s, 3) + (geographic(sc) ? " m/s" : "");
  }

  /**
   * What the top view draws of the wind: arrows {x, y, wx, wy} (local units), the lattice cell,
   * the largest horizontal wind, and a grid's outline. A uniform wind: the same arrow on a
   * WIND_LATTICE² lattice over the view. A grid: arrows at its nodes, as given (no
   * interpolation; every stride-th node so that about WIND_LATTICE fit per side), each node
   * placed at its exact local position (wgs84 grids: lon/lat → east-north-up).
   */
  function windArrows(sc, L, v) {
    const w = windOf(sc);
    if (!w) return null;
    const ext = v.xlim[1] - v.xlim[0], n = WIND_LATTICE;
    if (w.uniform) {
      const arrows = [];
      for (let j = 0; j < n; j++) {
        for (let i = 0; i < n; i++) {
          const x = v.xlim[0] + ((i + 0.5) * ext) / n, y = v.ylim[0] + ((j + 0.5) * (v.ylim[1] - v.ylim[0])) / n;
          arrows.push({ x, y, wx: w.uniform[0], wy: w.uniform[1] });
        }
      }
      return { arrows, cell: ext / n, largest: Math.hypot(w.uniform[0], w.uniform[1]), outline: null };
    }
    const g = w.grid;
    const u = g.u, vv = g.v, o = g.origin, h = g.spacing;
    if (!Array.isArray(u) || !Array.isArray(vv) || !u.length || !Array.isArray(u[0]) || !Array.isArray(o) || !Array.isArray(h)) return null;
    const ny = u.length, nx = u[0].length;
    const geo = sc.frame === "wgs84" && L.origin;
    const at = (i, j) => {
      const p = [o[0] + i * h[0], o[1] + j * h[1]];
      return geo ? enu(L.origin, p[0], p[1], L.origin.alt).slice(0, 2) : p;
    };
    const stride = Math.max(1, Math.ceil(Math.max(nx, ny) / n));
    const arrows = [];
    let largest = 0;
    for (let j = 0; j < ny; j++) {
      for (let i = 0; i < nx; i++) {
        const wx = Number((u[j] || [])[i]), wy = Number((vv[j] || [])[i]);
        if (!isFinite(wx) || !isFinite(wy)) continue;
        largest = Math.max(largest, Math.hypot(wx, wy));
        if (i % stride || j % stride) continue;
        const p = at(i, j);
        arrows.push({ x: p[0], y: p[1], wx, wy });
      }
    }
    const p00 = at(0, 0), p10 = at(Math.min(stride, nx - 1), 0), p01 = at(0, Math.min(stride, ny - 1));
    const step = Math.min(Math.hypot(p10[0] - p00[0], p10[1] - p00[1]), Math.hypot(p01[0] - p00[0], p01[1] - p00[1]));
    const cell = Math.min(step > 0 ? step : ext / n, ext / 6);
    const outline = [at(0, 0), at(nx - 1, 0), at(nx - 1, ny - 1), at(0, ny - 1)];
    return { arrows, cell, largest, outline };
  }

  /** An arrow from tail to tip (pixels) as an SVG path: the shaft and an open head. */
  function arrowPath(tail, tip) {
    const dx = tip[0] - tail[0], dy = tip[1] - tail[1], len = Math.hypot(dx, dy);
    const head = Math.max(2, Math.min(7, 0.35 * len)), ux = dx / len, uy = dy / len;
    const bx = tip[0] - head * ux, by = tip[1] - head * uy, nx = -uy * head * 0.5, ny = ux * head * 0.5;
    const p = (x, y) => x.toFixed(2) + "," + y.toFixed(2);
    return "M" + p(tail[0], tail[1]) + " L" + p(tip[0], tip[1]) + " M" + p(bx + nx, by + ny) + " L" + p(tip[0], tip[1]) + " L" + p(bx - nx, by - ny);
  }

  /**
   * The wind layer of the top view (under everything else): one path.wind-arrow per arrow,
   * centred on its point, the longest 0.8 of a cell; a grid's outline dashed; a legend with the
   * reference arrow (the largest wind) in the scenario's units and as a percentage of `speed`.
   */
  function drawWind(sc, L) {
    const v = state.view, layer = v.layer("wind");
    clear(layer);
    const q = windArrows(sc, L, v);
    // The legend gets its own line under the axis label (the view grows by it).
    ui.top.setAttribute("viewBox", q && q.largest > 0 ? "0 0 600 578" : "0 0 600 560");
    if (!q || !(q.largest > 0)) return;
    if (q.outline) el("polygon", { class: "wind-grid", points: pointsAttr(q.outline.map((p) => [v.x(p[0]), v.y(p[1])])) }, layer);
    const k = (0.8 * q.cell) / q.largest;
    for (const a of q.arrows) {
      const hx = 0.5 * k * a.wx, hy = 0.5 * k * a.wy;
      const tail = [v.x(a.x - hx), v.y(a.y - hy)], tip = [v.x(a.x + hx), v.y(a.y + hy)];
      if (Math.hypot(tip[0] - tail[0], tip[1] - tail[1]) < 0.5) continue;
      el("path", { class: "wind-arrow", "data-wx": a.wx, "data-wy": a.wy, d: arrowPath(tail, tip) }, layer);
    }
    const lg = el("g", { class: "legend", id: "wind-legend" }, ui.top);
    const len = Math.min(60, 0.8 * q.cell * v.sx);
    el("path", { class: "wind-arrow", d: arrowPath([72, 568], [72 + len, 568]) }, lg);
    const pct = isFinite(sc.speed) && sc.speed > 0 ? " (" + fmt((100 * q.largest) / sc.speed, 3) + " % of V)" : "";
    const what = q.outline
      ? "grid wind, largest " + windSpeedText(sc, q.largest) + pct + ", at its nodes"
      : "wind " + windSpeedText(sc, q.largest) + " from " + fmt(fromDeg(windOf(sc).uniform), 3) + "°" + pct;
    el("text", { class: "ticklabel", id: "wind-scale", x: 78 + len, y: 572 }, lg, what);
  }

  /** The wind controls from a scenario: its uniform wind's speed and direction, or empty. */
  function syncWindControls(sc) {
    const w = windOf(sc);
    ui.windSpeedUnit.textContent = sc && geographic(sc) ? "[m/s]" : "[length units per time unit]";
    ui.windNote.hidden = true;
    const round = (x) => String(Number(x.toPrecision(10)));
    if (w && w.uniform) {
      ui.windSpeed.value = round(Math.hypot(w.uniform[0], w.uniform[1]));
      ui.windFrom.value = round(fromDeg(w.uniform));
    } else {
      ui.windSpeed.value = "";
    }
    const vz = sc && sc.wind && Array.isArray(sc.wind.velocity) ? Number(sc.wind.velocity[2]) || 0 : 0;
    if ((w && w.grid) || vz) {
      ui.windNote.hidden = false;
      ui.windNote.textContent = w && w.grid
        ? "The scenario has a gridded wind (drawn at its nodes); a speed here replaces it with a uniform wind."
        : "The scenario's wind has a vertical component; a change here replaces it with a horizontal wind.";
    }
  }

  /** Write the controls' uniform wind into the scenario JSON (`still`: remove it) and redraw. */
  function applyWind(still) {
    let sc;
    try {
      sc = JSON.parse(ui.json.value);
    } catch (e) {
      sc = null;
    }
    ui.windNote.hidden = false;
    if (!sc || typeof sc !== "object" || Array.isArray(sc)) {
      ui.windNote.textContent = "The scenario JSON does not parse: fix it first (the wind was not applied).";
      return;
    }
    if (still) ui.windSpeed.value = "";
    const text = ui.windSpeed.value.trim(), s = Number(text), d = Number(ui.windFrom.value.trim() || "0");
    if (text === "") {
      delete sc.wind;
      ui.windNote.textContent = "Still air: the scenario has no wind.";
    } else if (!isFinite(s) || s < 0 || !isFinite(d)) {
      ui.windNote.textContent = "The wind speed must be a number ≥ 0 and the direction a number of degrees.";
      return;
    } else {
      sc.wind = { speed: s, from_deg: d };
      ui.windNote.textContent = "wind: " + JSON.stringify(sc.wind) + " (it must be slower than speed " + sc.speed + ")";
    }
    ui.json.value = prettyJson(sc);
    state.scenario = sc;
    state.extra = [];
    state.fitted = null;
    try {
      setupTopView(sc);
      renderObstacleTable(sc, null);
    } catch (_) {
      clear(ui.top);
    }
  }

  /** Obstacles at `scale` (per obstacle, size factor in [0, 1]); `outline` draws full-size ghosts. */
  function drawObstacles(sc, scale, outline) {
    const v = state.view;
    const layer = v.layer(outline ? "full" : "obstacles");
    clear(layer);
    (sc.obstacles || []).forEach((ob, i) => {
      const o = obstacleXY(ob);
      const f = outline ? 1 : Math.max(0, Math.min(1, scale && scale[i] !== undefined ? scale[i] : 1));
      if (!outline && f <= 0) return;
      const px = v.x(o.cx), py = v.y(o.cy);
      const attrs = {
        class: (outline ? "ghost " : "obstacle ") + ob.type,
        "data-index": i,
        cx: px.toFixed(2),
        cy: py.toFixed(2),
        rx: (o.a * f * v.sx).toFixed(2),
        ry: (o.b * f * v.sx).toFixed(2),
      };
      if (o.rot) attrs.transform = "rotate(" + (-o.rot * 180 / Math.PI).toFixed(3) + " " + px.toFixed(2) + " " + py.toFixed(2) + ")";
      el("ellipse", attrs, layer);
      if (outline) el("text", { class: "obstacle-label", x: px, y: py + 4, "text-anchor": "middle" }, layer, String(i));
    });
  }

  /** The geofences as sent: light polygons (holes outlined), circles, buffers as wide strokes. */
  function drawGeofences(L) {
    const v = state.view;
    const layer = v.layer("geofences");
    clear(layer);
    for (const f of L.fences) {
      const data = { "data-feature": f.feature, "data-part": f.part };
      let lx, ly;
      if (f.circle) {
        const cx = v.x(f.circle.c[0]), cy = v.y(f.circle.c[1]);
        if (f.buffer > 0) el("circle", Object.assign({ class: "geofence-buffer", cx, cy, r: ((f.circle.r + f.buffer) * v.sx).toFixed(2) }, data), layer);
        el("circle", Object.assign({ class: "geofence", cx, cy, r: (f.circle.r * v.sx).toFixed(2) }, data), layer);
        lx = cx; ly = cy;
      } else {
        const rings = f.rings.map((r) => r.map((p) => [v.x(p[0]), v.y(p[1])]));
        if (!rings.length) continue;
        // A buffer is the ring's Minkowski sum with a disk: a round-joined stroke 2·buffer wide.
        if (f.buffer > 0) {
          el("polygon", Object.assign({ class: "geofence-buffer", points: pointsAttr(rings[0]), "stroke-width": (2 * f.buffer * v.sx).toFixed(2) }, data), layer);
        }
        el("polygon", Object.assign({ class: "geofence", points: pointsAttr(rings[0]) }, data), layer);
        for (const hole of rings.slice(1)) el("polygon", Object.assign({ class: "geofence-hole", points: pointsAttr(hole) }, data), layer);
        const n = Math.max(1, rings[0].length - 1);
        lx = rings[0].slice(0, n).reduce((s, p) => s + p[0], 0) / n;
        ly = rings[0].slice(0, n).reduce((s, p) => s + p[1], 0) / n;
      }
      if (f.part === 0) el("text", { class: "geofence-label", x: lx, y: ly + 4, "text-anchor": "middle" }, layer, f.name);
    }
  }

  /** The result's fitted ellipses (`result.geofences`), dashed over the geofences; area inflation as title. */
  function drawFitted(L, fitted) {
    const v = state.view;
    const layer = v.layer("fitted");
    clear(layer);
    if (!L.origin || !Array.isArray(fitted)) return;
    for (const g of fitted) {
      const c = enu(L.origin, g.center[0], g.center[1], L.origin.alt);
      const px = v.x(c[0]), py = v.y(c[1]);
      const attrs = {
        class: "fitted",
        "data-feature": g.feature,
        "data-part": g.part,
        "data-obstacle": g.obstacle,
        cx: px.toFixed(2),
        cy: py.toFixed(2),
        rx: (g.semi_axes[0] * v.sx).toFixed(2),
        ry: (g.semi_axes[1] * v.sx).toFixed(2),
      };
      if (g.rotation) attrs.transform = "rotate(" + (-g.rotation * 180 / Math.PI).toFixed(3) + " " + px.toFixed(2) + " " + py.toFixed(2) + ")";
      const e = el("ellipse", attrs, layer);
      el("title", {}, e, "obstacle " + g.obstacle + ": fitted to geofence " + g.feature + (g.part ? "." + g.part : "") + ", area ×" + fmt(g.area_inflation, 3));
    }
  }

  function drawPath(points, cls) {
    const v = state.view;
    const layer = v.layer("path");
    clear(layer);
    if (!points || points.length < 2) return;
    el("polyline", { class: cls || "path", id: "live-path", points: pointsAttr(points.map((p) => [v.x(p[0]), v.y(p[1])])) }, layer);
  }

  // ------------------------------------------------------------------ tables

  /** The N_i / k_i table during the continuation (`p` = latest progress, or null). */
  /** The planner's obstacles: the scenario's, then one per geofence shape (in the service's order). */
  function tableObstacles(sc) {
    const fences = state.local && state.scenario === sc ? state.local.fences : [];
    return (sc.obstacles || []).concat(fences.map((f) => ({ type: "geofence: " + f.name + (f.part ? " #" + f.part : "") })));
  }

  function renderObstacleTable(sc, p) {
    const body = ui.obstacleBody;
    clear(body);
    tableObstacles(sc).forEach((ob, i) => {
      const N = p && p.N ? p.N[i] : null;
      const k = p && p.k ? p.k[i] : null;
      const scale = p && p.scale ? p.scale[i] : 0;
      const tr = renderObstacleRow(body, i, ob, N, k, scale, null);
      if (p && p.obstacle === i) tr.className = "active";
    });
  }

  function renderKV(node, rows) {
    clear(node);
    for (const [k, v] of rows) {
      const d = document.createElement("div");
      const a = document.createElement("span");
      a.className = "k";
      a.textContent = k;
      const b = document.createElement("span");
      b.className = "v";
      b.textContent = v;
      d.appendChild(a);
      d.appendChild(b);
      node.appendChild(d);
    }
  }

  // ------------------------------------------------------------------ live progress

  function onProgress(p) {
    state.pending = p;
    if (!state.frame) state.frame = requestAnimationFrame(flushProgress);
  }

  function flushProgress() {
    state.frame = 0;
    const p = state.pending;
    state.pending = null;
    if (!p || state.finished || !state.scenario) return;
    ensureInView(p.path);
    drawObstacles(state.local, p.scale, false);
    drawPath(p.path, "path live");
    renderObstacleTable(state.scenario, p);
    renderKV(ui.info, [
      ["strategy", p.strategy],
      ["obstacle", p.obstacle === null || p.obstacle === undefined ? "all" : String(p.obstacle)],
      ["step", String(p.step)],
      ["BVP solve", String(p.bvp_solve) + (p.converged ? " ✓" : " ✗")],
      ["flight time", fmt(p.flight_time, 6)],
      ["min clearance", fmt(p.min_clearance, 4)],
      ["mesh points", String(p.mesh_points)],
      ["Newton iterations", String(p.newton_iterations)],
      ["elapsed", fmt(p.elapsed_ms / 1000, 4) + " s"],
    ]);
  }

  // ------------------------------------------------------------------ final result

  function angleTicks() {
    const P = Math.PI;
    return [
      { v: -P, label: "−π" },
      { v: -P / 2, label: "−π/2" },
      { v: 0, label: "0" },
      { v: P / 2, label: "π/2" },
      { v: P, label: "π" },
    ];
  }

  function drawAngles(sc, r) {
    clear(ui.angles);
    const tr = r.trajectory || [];
    const t0 = tr.length ? tr[0].t : 0;
    const t1 = tr.length > 1 && tr[tr.length - 1].t > t0 ? tr[tr.length - 1].t : t0 + 1;
    const ax = axes(ui.angles, { x: 70, y: 14, w: 500, h: 220 }, [t0, t1], [-Math.PI * 1.08, Math.PI * 1.08], {
      yticks: angleTicks(),
      xlabel: "t [" + timeUnit(sc) + "]",
      ylabel: "angle [rad]",
    });
    const layer = ax.layer("lines");
    // Yaw, broken at ±π wraps.
    let seg = [];
    const segs = [seg];
    tr.forEach((p, i) => {
      if (i > 0 && Math.abs(p.yaw - tr[i - 1].yaw) > Math.PI) {
        seg = [];
        segs.push(seg);
      }
      seg.push([ax.x(p.t), ax.y(p.yaw)]);
    });
    for (const s of segs) if (s.length > 1) el("polyline", { class: "yaw", points: pointsAttr(s) }, layer);
    const pitch = tr.filter((p) => typeof p.pitch === "number").map((p) => [ax.x(p.t), ax.y(p.pitch)]);
    if (pitch.length > 1) el("polyline", { class: "pitch", points: pointsAttr(pitch) }, layer);
    // With a wind: the course over the ground (dashed) against the heading (= yaw).
    const course = tr.filter((p) => typeof p.course === "number");
    let cseg = [];
    const csegs = [cseg];
    course.forEach((p, i) => {
      if (i > 0 && Math.abs(p.course - course[i - 1].course) > Math.PI) {
        cseg = [];
        csegs.push(cseg);
      }
      cseg.push([ax.x(p.t), ax.y(p.course)]);
    });
    for (const s of csegs) if (s.length > 1) el("polyline", { class: "course", points: pointsAttr(s) }, layer);
    const lg = el("g", { class: "legend" }, ui.angles);
    el("line", { class: "yaw", x1: 80, y1: 290, x2: 104, y2: 290 }, lg);
    el("text", { class: "ticklabel", x: 110, y: 294 }, lg, course.length ? "heading = yaw θ" : "yaw θ");
    if (pitch.length > 1) {
      el("line", { class: "pitch", x1: 210, y1: 290, x2: 234, y2: 290 }, lg);
      el("text", { class: "ticklabel", x: 240, y: 294 }, lg, "pitch γ");
    }
    if (course.length > 1) {
      el("line", { class: "course", x1: 310, y1: 290, x2: 334, y2: 290 }, lg);
      el("text", { class: "ticklabel", x: 340, y: 294 }, lg, "course (ground track)");
    }
  }

  /** 3D: altitude against distance along the path, ellipsoid extents shaded under/over it. */
  function drawProfile(sc, r) {
    clear(ui.profile);
    const tr = (r.trajectory || []).map((p) => ({ position: localPos(p) }));
    if (sc.start.length !== 3 || tr.length < 2) {
      ui.profile.setAttribute("hidden", "");
      return;
    }
    ui.profile.removeAttribute("hidden");
    const s = [0];
    for (let i = 1; i < tr.length; i++) {
      const a = tr[i].position, b = tr[i - 1].position;
      s.push(s[i - 1] + Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
    }
    let zlo = Infinity, zhi = -Infinity;
    tr.forEach((p) => { zlo = Math.min(zlo, p.position[2]); zhi = Math.max(zhi, p.position[2]); });
    const bands = [];
    (state.local ? state.local.obstacles : sc.obstacles || []).forEach((ob, i) => {
      if (ob.type !== "ellipsoid") return;
      const [xc, yc, zc] = ob.center, [a, b, c] = ob.semi_axes;
      let run = null;
      tr.forEach((p, j) => {
        const q = ((p.position[0] - xc) / a) ** 2 + ((p.position[1] - yc) / b) ** 2;
        if (q < 1) {
          const h = c * Math.sqrt(1 - q);
          if (!run) { run = { i, up: [], lo: [] }; bands.push(run); }
          run.up.push([s[j], zc + h]);
          run.lo.push([s[j], zc - h]);
          zlo = Math.min(zlo, zc - h);
          zhi = Math.max(zhi, zc + h);
        } else run = null;
      });
    });
    const pad = (zhi - zlo) * 0.08 || 1;
    const total = s[s.length - 1] || 1;
    const ax = axes(ui.profile, { x: 70, y: 14, w: 500, h: 220 }, [0, total], [zlo - pad, zhi + pad], {
      xlabel: "distance along path [" + unit(sc) + "]",
      ylabel: "z [" + unit(sc) + "]",
    });
    const layer = ax.layer("bands");
    for (const b of bands) {
      const pts = b.up.concat(b.lo.slice().reverse()).map((p) => [ax.x(p[0]), ax.y(p[1])]);
      el("polygon", { class: "extent", "data-index": b.i, points: pointsAttr(pts) }, layer);
    }
    el("polyline", { class: "path", points: pointsAttr(tr.map((p, j) => [ax.x(s[j]), ax.y(p.position[2])])) }, ax.layer("path"));
  }

  function renderStats(r) {
    const st = r.stats || {};
    const rows = [
      ["status", r.status],
      ["strategy", r.strategy],
      ["flight time", formatFlightTime(r.flight_time)],
      ["path length", fmt(r.path_length, 6)],
      ["mesh points", st.mesh_points],
      ["ODE evaluations", st.ode_evals],
      ["BC evaluations", st.bc_evals],
      ["Newton iterations", st.newton_iterations],
      ["BVP solves", st.bvp_solves],
      ["wall time (ms)", fmt(st.wall_time_ms, 6)],
    ];
    const tr = r.trajectory || [];
    const crab = tr.filter((p) => typeof p.course === "number" && typeof p.heading === "number")
      .map((p) => Math.abs(Math.atan2(Math.sin(p.heading - p.course), Math.cos(p.heading - p.course))));
    if (crab.length) rows.push(["heading − course (largest)", fmt((Math.max(...crab) * 180) / Math.PI, 4) + "°"]);
    const gs = tr.map((p) => p.ground_speed).filter((g) => typeof g === "number");
    if (gs.length) rows.push(["ground speed (min – max)", fmt(Math.min(...gs), 4) + " – " + fmt(Math.max(...gs), 4)]);
    if (typeof r.lower_bound === "number") rows.push(["lower bound", fmt(r.lower_bound, 6)]);
    if (typeof r.optimality_gap === "number") rows.push(["optimality gap", fmt(r.optimality_gap * 100, 4) + " %"]);
    (r.obstacles || []).forEach((o, i) => rows.push(["clearance obstacle " + i, fmt(o.clearance, 4)]));
    clear(ui.statsBody);
    for (const [k, v] of rows) {
      const tr = document.createElement("tr");
      const th = document.createElement("th");
      th.textContent = k;
      const td = document.createElement("td");
      td.textContent = v === undefined || v === null ? "—" : String(v);
      tr.appendChild(th);
      tr.appendChild(td);
      ui.statsBody.appendChild(tr);
    }
  }

  function renderResult(r) {
    const sc = state.scenario;
    state.result = r;
    ui.download.disabled = false;
    ui.results.hidden = false;
    ui.results.classList.toggle("dim-3", sc.start.length === 3);
    ui.flightTime.textContent = formatFlightTime(r.flight_time);
    ui.flightTimeUnit.textContent = typeof r.flight_time === "number" ? timeUnit(sc) : "";
    const w = windOf(sc);
    ui.windSummary.textContent = !w ? "in still air"
      : w.uniform ? "over the ground, in a wind of " + windSpeedText(sc, Math.hypot(w.uniform[0], w.uniform[1])) + " from " + fmt(fromDeg(w.uniform), 3) + "°"
      : "over the ground, in the scenario's gridded wind";
    const tr = r.trajectory || [];
    ensureInView(tr.map(localPos));
    drawObstacles(state.local, null, false);
    state.fitted = r.geofences || null;
    drawFitted(state.local, state.fitted);
    drawPath(tr.map(localPos), "path final");
    const alt = state.view.layer("alternatives");
    clear(alt);
    for (const a of r.alternatives || []) {
      const pts = (a.trajectory || []).map(localPos).map((q) => [state.view.x(q[0]), state.view.y(q[1])]);
      if (pts.length > 1) el("polyline", { class: "alternative", points: pointsAttr(pts) }, alt);
    }
    renderFinalObstacleTable(sc, r);
    drawAngles(sc, r);
    drawProfile(sc, r);
    renderStats(r);
    if (r.status === "failed" && r.failure) {
      ui.failure.hidden = false;
      ui.failure.textContent = "failed: " + r.failure.reason;
    } else {
      ui.failure.hidden = true;
    }
  }

  function renderFinalObstacleTable(sc, r) {
    clear(ui.obstacleBody);
    const body = ui.obstacleBody;
    tableObstacles(sc).forEach((ob, i) => {
      const o = (r.obstacles || [])[i];
      renderObstacleRow(body, i, ob, o ? o.N : null, o ? o.k : null, 1, o ? o.clearance : null);
    });
  }

  function renderObstacleRow(body, i, ob, N, k, scale, clearance) {
    const tr = document.createElement("tr");
    const cells = [String(i), ob.type, N === null || N === undefined ? "—" : String(N), fmt(k, 4)];
    for (const c of cells) {
      const td = document.createElement("td");
      td.textContent = c;
      tr.appendChild(td);
    }
    const td = document.createElement("td");
    const bar = document.createElement("div");
    bar.className = "bar";
    const fill = document.createElement("span");
    const f = Math.max(0, Math.min(1, typeof scale === "number" ? scale : 0));
    fill.style.width = (100 * f).toFixed(1) + "%";
    bar.title = "size " + fmt(f, 3);
    bar.appendChild(fill);
    td.appendChild(bar);
    tr.appendChild(td);
    const tdc = document.createElement("td");
    tdc.textContent = clearance === null || clearance === undefined ? "" : fmt(clearance, 4);
    if (typeof clearance === "number" && clearance < 0) tdc.className = "bad";
    tr.appendChild(tdc);
    body.appendChild(tr);
    return tr;
  }

  // ------------------------------------------------------------------ job lifecycle

  function closeStream() {
    if (state.source) {
      state.source.close();
      state.source = null;
    }
  }

  function parseData(ev) {
    try {
      return ev.data ? JSON.parse(ev.data) : null;
    } catch (_) {
      return null;
    }
  }

  function hideExports() {
    ui.exports.hidden = true;
    for (const a of ui.exportLinks) {
      a.removeAttribute("href");
      a.classList.remove("unavailable");
      a.removeAttribute("title");
    }
  }

  /** Links to the downloads of a finished job; those it cannot give are marked unavailable. */
  function showExports(kind, result) {
    if (!state.jobId) return;
    const base = API + "/plans/" + encodeURIComponent(state.jobId) + "/";
    const hasTrajectory =
      kind === "succeeded" && !!result && result.status !== "failed" && (result.trajectory || []).length > 0;
    const hasOrigin = !!(state.scenario && state.scenario.origin);
    for (const a of ui.exportLinks) {
      const what = a.dataset.export;
      let why = "";
      if (what !== "plot.svg" && !hasTrajectory) why = "the job " + kind + ": no trajectory to export";
      else if (what === "mission.plan" && !hasOrigin) why = "a QGroundControl mission needs the scenario's origin {lat, lon, alt}";
      if (why) {
        a.removeAttribute("href");
        a.classList.add("unavailable");
        a.title = why;
      } else {
        a.href = base + what;
        a.classList.remove("unavailable");
        a.title = "GET " + base + what;
      }
    }
    ui.exports.hidden = false;
  }

  async function cancelJob() {
    if (!state.jobId || state.finished) return;
    ui.cancel.disabled = true;
    try {
      await fetchJson(API + "/plans/" + encodeURIComponent(state.jobId), {
        method: "DELETE",
        headers: { Accept: "application/json" },
      });
      if (!state.finished) ui.badge.textContent = "cancelling";
      // The event stream delivers the final `cancelled` event; poll in case it is gone.
      if (!state.source) pollJob();
    } catch (e) {
      if (state.finished) return;
      // 409: it ended meanwhile; the stream brings the final event.
      showError("cancel: " + e.message);
      ui.cancel.disabled = false;
    }
  }

  /** A terminal job object (from the stream or from polling). */
  function finish(kind, job) {
    if (state.finished) return;
    if (state.frame) cancelAnimationFrame(state.frame);
    state.frame = 0;
    // Show the last progress report too (it may still be waiting for an animation frame).
    if (state.pending) flushProgress();
    state.finished = true;
    closeStream();
    // The job object carries the PlanResult in `result`; accept a bare PlanResult too.
    const result = job && job.result ? job.result : job && Array.isArray(job.trajectory) ? job : null;
    showExports(kind, result);
    if (kind === "succeeded" && result) {
      renderResult(result);
      if (result.status === "failed") {
        showError("plan failed: " + (result.failure ? result.failure.reason : "unknown reason"));
        setState("error", "failed");
      } else {
        setState("done", "succeeded");
      }
      return;
    }
    if (result) renderResult(result);
    let msg;
    if (kind === "cancelled") msg = "the plan was cancelled";
    else if (job && job.error) msg = "plan failed: " + apiErrorText("", { error: job.error });
    else if (result && result.failure) msg = "plan failed: " + result.failure.reason;
    else if (kind === "succeeded") msg = "the job succeeded but carried no result";
    else msg = "plan failed";
    showError(msg);
    setState("error", kind === "succeeded" ? "api-error" : kind);
  }

  async function pollJob() {
    const url = state.links && state.links.self ? state.links.self : API + "/plans/" + encodeURIComponent(state.jobId);
    try {
      const job = await fetchJson(url, { headers: { Accept: "application/json" } });
      if (job && TERMINAL.includes(job.status)) finish(job.status, job);
      return job;
    } catch (e) {
      return null;
    }
  }

  function openStream(id, links) {
    const url = links && links.events ? links.events : API + "/plans/" + encodeURIComponent(id) + "/events";
    const es = new EventSource(url);
    state.source = es;
    es.addEventListener("queued", () => { ui.badge.textContent = "queued"; });
    es.addEventListener("started", () => { ui.badge.textContent = "running"; });
    es.addEventListener("progress", (ev) => {
      state.streamErrors = 0;
      const p = parseData(ev);
      if (p) onProgress(p);
    });
    for (const kind of TERMINAL) {
      es.addEventListener(kind, (ev) => finish(kind, parseData(ev)));
    }
    es.onerror = async () => {
      if (state.finished) return;
      state.streamErrors += 1;
      // The stream may have ended (job done) or dropped: ask the job itself.
      const job = await pollJob();
      if (state.finished) return;
      if (!job && (es.readyState === EventSource.CLOSED || state.streamErrors >= 5)) {
        closeStream();
        state.finished = true;
        showError("lost the connection to the event stream of job " + id);
        setState("error", "api-error");
      } else if (es.readyState === EventSource.CLOSED) {
        // Closed but the job is still running: reopen.
        openStream(id, links);
      }
    };
  }

  function readScenario() {
    const text = ui.json.value.trim();
    if (!text) throw new Error("enter or choose a scenario first");
    let sc;
    try {
      sc = JSON.parse(text);
    } catch (e) {
      throw new Error("the scenario is not valid JSON: " + e.message);
    }
    if (!sc || typeof sc !== "object" || Array.isArray(sc)) throw new Error("the scenario must be a JSON object");
    if (!Array.isArray(sc.start) || !Array.isArray(sc.goal)) throw new Error("the scenario needs start and goal arrays (field: start)");
    sc.solver = Object.assign({}, sc.solver || {}, { strategy: ui.strategy.value });
    return sc;
  }

  async function submit() {
    clearError();
    closeStream();
    state.finished = false;
    state.streamErrors = 0;
    state.result = null;
    state.fitted = null;
    ui.results.hidden = true;
    ui.download.disabled = true;
    hideExports();
    ui.info.textContent = "";
    ui.jobId.textContent = "";
    let sc;
    try {
      sc = readScenario();
    } catch (e) {
      showError(e.message);
      setState("error", "api-error");
      return;
    }
    state.scenario = sc;
    state.extra = [];
    try {
      setupTopView(sc);
      renderObstacleTable(sc, null);
    } catch (e) {
      // Malformed geometry: let the API explain; draw nothing.
      clear(ui.top);
    }
    setState("submitting");
    let job;
    try {
      job = await fetchJson(API + "/plans", {
        method: "POST",
        headers: { "Content-Type": "application/json", Accept: "application/json" },
        body: JSON.stringify(sc),
      });
    } catch (e) {
      showError(e.message);
      setState("error", "api-error");
      return;
    }
    if (!job || !job.id) {
      showError("unexpected response from POST /v1/plans: " + JSON.stringify(job).slice(0, 300));
      setState("error", "api-error");
      return;
    }
    state.jobId = job.id;
    state.links = job.links || {};
    ui.jobId.textContent = "job " + job.id;
    setState("running");
    if (TERMINAL.includes(job.status) && job.result) {
      finish(job.status, job);
      return;
    }
    openStream(job.id, state.links);
  }

  // ------------------------------------------------------------------ scenarios

  /** JSON with two-space indentation, but arrays of numbers kept on one line. */
  function prettyJson(v) {
    return JSON.stringify(v, null, 2).replace(/\[\s*(-?[\d.eE+-]+(?:\s*,\s*-?[\d.eE+-]+)*)\s*\]/g, (_, inner) =>
      "[" + inner.split(/\s*,\s*/).join(", ") + "]"
    );
  }

  function chooseScenario(i) {
    const entry = state.scenarios[i];
    if (!entry) return;
    ui.json.value = prettyJson(entry.scenario);
    const strat = entry.scenario && entry.scenario.solver && entry.scenario.solver.strategy;
    if (strat) ui.strategy.value = strat;
    try {
      const sc = JSON.parse(ui.json.value);
      state.scenario = sc;
      state.extra = [];
      state.fitted = null;
      syncWindControls(sc);
      setupTopView(sc);
      renderObstacleTable(sc, null);
    } catch (_) {
      /* ignore */
    }
  }

  async function loadScenarios() {
    try {
      const list = await fetchJson(API + "/scenarios", { headers: { Accept: "application/json" } });
      if (!Array.isArray(list) || !list.length) throw new Error("no bundled scenarios");
      state.scenarios = list;
      clear(ui.select);
      list.forEach((s, i) => {
        const o = document.createElement("option");
        o.value = String(i);
        o.textContent = s.name || (s.scenario && s.scenario.name) || "scenario " + (i + 1);
        ui.select.appendChild(o);
      });
      ui.select.disabled = false;
      // Deep link: ?scenario=<name>&strategy=<strategy>&run=1
      const q = new URLSearchParams(window.location.search);
      const wanted = list.findIndex((s) => s.name === q.get("scenario"));
      const idx = wanted >= 0 ? wanted : 0;
      ui.select.value = String(idx);
      chooseScenario(idx);
      const strat = q.get("strategy");
      if (strat && ["simultaneous", "sequential", "global"].includes(strat)) ui.strategy.value = strat;
      if (q.get("run") === "1") submit();
    } catch (e) {
      clear(ui.select);
      const o = document.createElement("option");
      o.textContent = "(none available)";
      ui.select.appendChild(o);
      ui.note.hidden = false;
      ui.note.textContent = "Could not load the bundled scenarios (" + e.message + "); paste a scenario below.";
    }
  }

  function downloadResult() {
    if (!state.result) return;
    const blob = new Blob([JSON.stringify(state.result, null, 2)], { type: "application/json" });
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = (state.result.name || (state.scenario && state.scenario.name) || "plan") + ".result.json";
    document.body.appendChild(a);
    a.click();
    setTimeout(() => {
      URL.revokeObjectURL(a.href);
      a.remove();
    }, 0);
  }

  ui.select.addEventListener("change", () => chooseScenario(Number(ui.select.value)));
  ui.submit.addEventListener("click", submit);
  ui.download.addEventListener("click", downloadResult);
  ui.cancel.addEventListener("click", cancelJob);
  ui.windSpeed.addEventListener("change", () => applyWind(false));
  ui.windFrom.addEventListener("change", () => { if (ui.windSpeed.value.trim() !== "") applyWind(false); });
  ui.windStill.addEventListener("click", () => applyWind(true));
  ui.json.addEventListener("change", () => {
    try {
      syncWindControls(JSON.parse(ui.json.value));
    } catch (_) {
      /* the submit names the error */
    }
  });
  ui.json.addEventListener("keydown", (e) => {
    if (e.key === "Enter" && (e.ctrlKey || e.metaKey)) submit();
  });
  window.addEventListener("beforeunload", closeStream);

  // Test hooks (pure helpers only).
  window.uavplan = { formatFlightTime, apiErrorText, windOf, fromDeg };

  setState("idle");
  loadScenarios();
})();
