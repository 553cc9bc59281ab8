// motplan report.html (motplan/report.py): inflate plotly.js and the members' curves,
// then draw the fronts, the member table and the chosen member's figures.
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("motplan-data").textContent);
  const M = D.members;
  const N = M.key.length;
  const NOBS = D.obstacles.length;
  const COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"];
  const PICK_COLOUR = "#111111", REFINED_COLOUR = "#d62728";
  const OBS_COLOURS = ["#d62728", "#9467bd", "#7f7f7f", "#8c564b", "#bcbd22", "#17becf"];
  const state = { order: [], sortCol: null, sortDir: 1, shown: [], chosen: null, curves: null };
  window.motplanReport = { ready: false, state: state, data: D };

  function bytesOf(b64) {
    const s = atob(b64.trim());
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  async function inflate(b64) {
    const stream = new Blob([bytesOf(b64)]).stream().pipeThrough(new DecompressionStream("deflate"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }
  function loadScript(bytes) {
    return new Promise(function (resolve, reject) {
      const url = URL.createObjectURL(new Blob([bytes], { type: "text/javascript" }));
      const el = document.createElement("script");
      el.src = url;
      el.onload = function () { URL.revokeObjectURL(url); resolve(); };
      el.onerror = function () { reject(new Error("plotly.js did not load")); };
      document.head.appendChild(el);
    });
  }
  function fmt(v, digits) {
    if (v === null || v === undefined || !isFinite(v)) return "";
    const a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(digits - 1);
    return Number(v.toPrecision(digits)).toString();
  }
  function esc(s) {
    return String(s).replace(/[&<>"]/g, function (c) {
      return { "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[c];
    });
  }

  // ------------------------------------------------------------------ header
  function header() {
    document.getElementById("scenario").innerHTML = D.scenario.map(function (l) {
      return "<div>" + l + "</div>";
    }).join("");
    const rows = ["<tr><th>reported motion</th><th>dense verdict (certificate)</th>" +
      "<th>closest to a limit</th><th>at t [s]</th><th>mu_avg</th></tr>"];
    D.verdicts.forEach(function (v) {
      rows.push("<tr><td>" + esc(v.label) + "</td><td class='" + (v.feasible ? "ok" : "bad") +
        "'>" + (v.feasible ? "feasible at every instant" : "VIOLATES A LIMIT") + "</td><td>" +
        esc(v.worst) + " " + fmt(v.value, 4) + "</td><td>" + fmt(v.time, 4) + "</td><td>" +
        fmt(v.mu, 3) + "</td></tr>");
    });
    document.getElementById("verdicts").innerHTML = rows.join("");
    document.getElementById("footer").textContent = "Written by motplan from " + D.run_dir +
      " (plotly.js " + D.plotly_version + ", embedded). Re-check every motion densely with: " +
      "motplan verify " + D.run_arg;
  }

  // ------------------------------------------------------------------ rows
  // colour groups: each algorithm's members, the fuzzy picks, the refined motions
  function group(i) {
    if (M.source[i] === "refined") return D.algorithms.length + 1;
    if (M.pick[i]) return D.algorithms.length;
    return D.algorithms.indexOf(M.source[i]);
  }
  function groupColour(g) {
    if (g === D.algorithms.length) return PICK_COLOUR;
    if (g === D.algorithms.length + 1) return REFINED_COLOUR;
    return COLOURS[g % COLOURS.length];
  }
  function sourceName(i) {
    const a = D.algorithms.indexOf(M.source[i]);
    return a >= 0 ? D.alg_names[a] : "refined";
  }
  // plotted values of objective k (log10 for a log axis)
  function axisValue(k, v) {
    const ax = D.objectives[k];
    return ax.kind === "log" ? Math.log10(Math.max(v, ax.bottom)) : v;
  }

  // ------------------------------------------------------------------ parcoords
  let dims = null;
  function buildDims() {
    const sources = D.algorithms.concat(["refined"]);
    const srcNames = D.alg_names.concat(["refined"]);
    const order = state.order;
    const d = [{ label: "front", values: order.map(function (i) { return sources.indexOf(M.source[i]); }),
      tickvals: sources.map(function (_, j) { return j; }), ticktext: srcNames,
      range: [-0.5, sources.length - 0.5] },
    { label: D.polished_label, values: order.map(function (i) { return M.polished[i] ? 1 : 0; }),
      tickvals: [0, 1], ticktext: ["no", "yes"], range: [-0.3, 1.3] }];
    D.objectives.forEach(function (ax, k) {
      const dim = { label: ax.name + (ax.unit ? " [" + ax.unit + "]" : "") +
        (ax.maximize ? " (max)" : "") + (ax.kind === "log" ? " log10" : ""),
        values: order.map(function (i) { return axisValue(k, M.f[i][k]); }) };
      const lo = Math.min.apply(null, dim.values), hi = Math.max.apply(null, dim.values);
      if (!(hi > lo)) dim.range = [lo - 1, hi + 1];
      d.push(dim);
    });
    D.obstacles.forEach(function (o, j) {
      d.push({ label: "clearance " + o.name + " [m]",
        values: order.map(function (i) { return M.clear[i][j]; }) });
    });
    return d;
  }
  function inRange(v, cr) {
    if (!cr) return true;
    const ranges = Array.isArray(cr[0]) ? cr : [cr];
    return ranges.some(function (r) { return v >= r[0] && v <= r[1]; });
  }
  function filtered() {
    const gd = document.getElementById("parcoords");
    const cur = gd.data[0].dimensions;
    const out = [];
    state.order.forEach(function (i, row) {
      for (let d = 0; d < cur.length; d++) {
        if (!inRange(cur[d].values[row], cur[d].constraintrange)) return;
      }
      out.push(i);
    });
    return out;
  }
  function parcoords() {
    // the highlighted rows last: drawn on top
    const idx = Array.from({ length: N }, function (_, i) { return i; });
    state.order = idx.filter(function (i) { return group(i) < D.algorithms.length; })
      .concat(idx.filter(function (i) { return group(i) >= D.algorithms.length; }));
    dims = buildDims();
    const G = D.algorithms.length + 2;
    const scale = [];
    for (let g = 0; g < G; g++) {
      scale.push([g / G, groupColour(g)], [(g + 1) / G, groupColour(g)]);
    }
    const trace = { type: "parcoords", dimensions: dims,
      line: { color: state.order.map(group), colorscale: scale, cmin: -0.5, cmax: G - 0.5 },
      labelangle: -20, labelfont: { size: 11 }, tickfont: { size: 10 } };
    const legend = D.alg_names.map(function (n, g) {
      return "<span class='swatch' style='background:" + groupColour(g) + "'></span>" + esc(n) + " front";
    });
    legend.push("<span class='swatch' style='background:" + PICK_COLOUR + "'></span>fuzzy pick");
    legend.push("<span class='swatch' style='background:" + REFINED_COLOUR +
      "'></span>refined motion (picks, polishing, motplan refine)");
    document.getElementById("legend").innerHTML = legend.join("");
    document.getElementById("total").textContent = N;
    const gd = document.getElementById("parcoords");
    return Plotly.newPlot(gd, [trace], { margin: { l: 70, r: 70, t: 70, b: 30 } },
      { responsive: true, displaylogo: false }).then(function () {
      gd.on("plotly_restyle", refresh);
    });
  }

  // ------------------------------------------------------------------ table
  function columns() {
    const c = [{ name: "member", get: function (i) { return M.key[i]; }, text: true },
      { name: "what", get: function (i) { return M.pick[i] ? "fuzzy pick" : M.kind[i] === "member" ?
        sourceName(i) + " member" : M.label[i]; }, text: true }];
    D.objectives.forEach(function (ax, k) {
      c.push({ name: ax.name, get: function (i) { return M.f[i][k]; } });
    });
    D.obstacles.forEach(function (o, j) {
      c.push({ name: "clear. " + o.name + " [m]", get: function (i) { return M.clear[i][j]; } });
    });
    c.push({ name: "polished front", get: function (i) { return M.polished[i] ? "yes" : ""; }, text: true });
    return c;
  }
  const COLS = columns();
  function refresh() {
    let rows = filtered();
    if (state.sortCol !== null) {
      const col = COLS[state.sortCol], dir = state.sortDir;
      rows = rows.slice().sort(function (a, b) {
        const x = col.get(a), y = col.get(b);
        return (x < y ? -1 : x > y ? 1 : 0) * dir;
      });
    }
    state.shown = rows;
    document.getElementById("count").textContent = rows.length;
    const head = COLS.map(function (c, j) {
      const mark = state.sortCol === j ? (state.sortDir > 0 ? " \u25b2" : " \u25bc") : "";
      return "<th data-col='" + j + "'" + (c.text ? " class='text'" : "") + ">" + esc(c.name) + mark + "</th>";
    }).join("");
    document.querySelector("#members thead").innerHTML = "<tr>" + head + "</tr>";
    document.querySelector("#members tbody").innerHTML = rows.map(function (i) {
      const cls = (M.pick[i] ? "pick " : "") + (i === state.chosen ? "chosen" : "");
      return "<tr data-i='" + i + "' class='" + cls + "'>" + COLS.map(function (c) {
        const v = c.get(i);
        return c.text ? "<td class='text'>" + esc(v) + "</td>" : "<td>" + fmt(v, 5) + "</td>";
      }).join("") + "</tr>";
    }).join("");
  }
  function tableEvents() {
    document.querySelector("#members thead").addEventListener("click", function (ev) {
      const th = ev.target.closest("th");
      if (!th) return;
      const j = Number(th.dataset.col);
      state.sortDir = state.sortCol === j ? -state.sortDir : 1;
      state.sortCol = j;
      refresh();
    });
    document.querySelector("#members tbody").addEventListener("click", function (ev) {
      const tr = ev.target.closest("tr");
      if (tr) choose(Number(tr.dataset.i));
    });
    document.getElementById("reset").addEventListener("click", function () {
      const gd = document.getElementById("parcoords");
      const upd = {};
      gd.data[0].dimensions.forEach(function (_, d) { upd["dimensions[" + d + "].constraintrange"] = null; });
      Plotly.restyle(gd, upd);
    });
  }

  // ------------------------------------------------------------------ curves
  async function decodeCurves() {
    const c = D.curves;
    const lo = new Float32Array((await inflate(c.lo)).buffer);
    const hi = new Float32Array((await inflate(c.hi)).buffer);
    const raw = await inflate(c.data);
    const data = c.bits <= 8 ? raw : new Uint16Array(raw.buffer);
    const C = c.layout.reduce(function (s, l) { return s + l[1]; }, 0);
    const offset = {};
    let o = 0;
    c.layout.forEach(function (l) { offset[l[0]] = o; o += l[1]; });
    state.curves = { lo: lo, hi: hi, data: data, C: C, nt: c.n_t, top: (1 << c.bits) - 1, offset: offset };
  }
  // channel ch (e.g. "q", 2) of member i: n_t floats
  function curve(i, name, j) {
    const s = state.curves, ch = s.offset[name] + j;
    const base = (i * s.C + ch) * s.nt, lo = s.lo[i * s.C + ch], hi = s.hi[i * s.C + ch];
    const out = new Array(s.nt);
    let d1 = 0, q = 0;
    for (let t = 0; t < s.nt; t++) {
      d1 = (d1 + s.data[base + t]) & s.top;
      q = (q + d1) & s.top;
      out[t] = lo + q / s.top * (hi - lo);
    }
    return out;
  }
  function times(i) {
    const T = M.T[i], nt = state.curves.nt;
    return Array.from({ length: nt }, function (_, t) { return T * t / (nt - 1); });
  }

  // ------------------------------------------------------------------ member figures
  const ROWS = [["q", "displacement", "rad"], ["qd", "velocity", "rad/s"],
    ["qdd", "acceleration", "rad/s\u00b2"], ["jerk", "jerk", "rad/s\u00b3"]];
  function figMotion(i, t) {
    const traces = [], n = D.n_joints;
    ROWS.forEach(function (r, row) {
      for (let j = 0; j < n; j++) {
        const y = curve(i, r[0], j);
        let lo, hi;
        if (r[0] === "q") { lo = D.limits.q[0][j]; hi = D.limits.q[1][j]; }
        else { hi = D.limits[r[0]][j]; lo = -hi; }
        const mid = (lo + hi) / 2, half = (hi - lo) / 2;
        traces.push({ type: "scatter", mode: "lines", x: t, y: y.map(function (v) { return (v - mid) / half; }),
          customdata: y, name: "joint " + (j + 1), legendgroup: "j" + j, showlegend: row === 0,
          line: { color: COLOURS.concat(["#d62728", "#7f7f7f", "#bcbd22", "#17becf"])[j % 10], width: 1.5 },
          xaxis: "x", yaxis: row === 0 ? "y" : "y" + (row + 1),
          hovertemplate: "joint " + (j + 1) + " " + r[1] + " %{customdata:.4g} " + r[2] +
            " (%{y:.0%} of the limit)<extra></extra>" });
      }
    });
    const layout = { title: { text: "joint motion against the limits (1 = the limit; for q the range)", font: { size: 13 } },
      showlegend: true,
      legend: { orientation: "h", y: -0.08 }, margin: { l: 60, r: 20, t: 40, b: 40 },
      xaxis: { title: { text: "time [s]" }, anchor: "y4" }, shapes: [] };
    ROWS.forEach(function (r, row) {
      const ya = row === 0 ? "yaxis" : "yaxis" + (row + 1), yr = row === 0 ? "y" : "y" + (row + 1);
      layout[ya] = { title: { text: r[1], font: { size: 11 } }, range: [-1.15, 1.15],
        domain: [1 - (row + 1) / 4 + 0.02, 1 - row / 4 - 0.02], zeroline: false };
      [1, -1].forEach(function (b) {
        layout.shapes.push({ type: "rect", xref: "paper", yref: yr, x0: 0, x1: 1,
          y0: b, y1: 1.15 * b, fillcolor: "red", opacity: 0.1, line: { width: 0 } });
        layout.shapes.push({ type: "line", xref: "paper", yref: yr, x0: 0, x1: 1,
          y0: b, y1: b, line: { color: "black", dash: "dash", width: 1 } });
      });
    });
    return Plotly.react("fig-motion", traces, layout, { displaylogo: false });
  }
  function ellipsoid(o, t) {
    // an ellipsoid's meridians and parallels, or the surface grid the record gives
    // (o.surface: a box, plane, capsule or cylinder, in its body frame)
    const S = o.surface, nu = S ? S[0].length : 24, nv = S ? S.length : 12, X = [], Y = [], Z = [];
    const c = Math.cos(o.spin * t), s = Math.sin(o.spin * t);
    for (let a = 0; a < nv; a++) {
      const v = Math.PI * a / (nv - 1), rx = [], ry = [], rz = [];
      for (let b = 0; b < nu; b++) {
        const u = 2 * Math.PI * b / (nu - 1);
        const px = S ? S[a][b][0] : o.semi_axes[0] * Math.cos(u) * Math.sin(v);
        const py = S ? S[a][b][1] : o.semi_axes[1] * Math.sin(u) * Math.sin(v);
        const pz = S ? S[a][b][2] : o.semi_axes[2] * Math.cos(v);
        rx.push(c * px - s * py + o.center[0] + o.velocity[0] * t);
        ry.push(s * px + c * py + o.center[1] + o.velocity[1] * t);
        rz.push(pz + o.center[2] + o.velocity[2] * t);
      }
      X.push(rx); Y.push(ry); Z.push(rz);
    }
    return { X: X, Y: Y, Z: Z };
  }
  function figPath(i, t) {
    const x = curve(i, "tool", 0), y = curve(i, "tool", 1), z = curve(i, "tool", 2);
    const T = M.T[i];
    const traces = [{ type: "scatter3d", mode: "lines", x: x, y: y, z: z, name: "tool path",
      line: { width: 6, color: t, colorscale: "Viridis", colorbar: { title: { text: "t [s]" }, len: 0.5 } },
      hovertemplate: "t %{line.color:.2f} s<extra></extra>" },
    { type: "scatter3d", mode: "markers", x: [x[0]], y: [y[0]], z: [z[0]], name: "start",
      marker: { color: "green", size: 6 } },
    { type: "scatter3d", mode: "markers", x: [x[x.length - 1]], y: [y[y.length - 1]], z: [z[z.length - 1]],
      name: "goal", marker: { color: "red", size: 6, symbol: "x" } }];
    [["start", "solid"], ["goal", "dot"]].forEach(function (w) {
      const P = D.arm[w[0]];
      traces.push({ type: "scatter3d", mode: "lines+markers", name: "arm at " + w[0],
        x: P.map(function (p) { return p[0]; }), y: P.map(function (p) { return p[1]; }),
        z: P.map(function (p) { return p[2]; }), line: { color: "#555", width: 4, dash: w[1] },
        marker: { size: 2, color: "#555" } });
    });
    D.marks.lines.forEach(function (l) {  // the approach's and retreat's lines
      traces.push({ type: "scatter3d", mode: "lines", name: l[0] + " line", x: [l[1][0][0], l[1][1][0]],
        y: [l[1][0][1], l[1][1][1]], z: [l[1][0][2], l[1][1][2]], line: { color: "black", width: 5, dash: "dash" } });
    });
    D.marks.vias.forEach(function (v) {
      traces.push({ type: "scatter3d", mode: "markers", name: "via " + v[0], x: [v[1][0]], y: [v[1][1]],
        z: [v[1][2]], marker: { color: "magenta", size: 6, symbol: "diamond" } });
    });
    D.obstacles.forEach(function (o, j) {
      const moving = o.velocity.some(function (v) { return v !== 0; }) || o.spin !== 0;
      const inst = moving ? [[0, 0.45], [T, 0.15]] : [[0, 0.35]];
      inst.forEach(function (it) {
        const e = ellipsoid(o, it[0]);
        const col = OBS_COLOURS[j % OBS_COLOURS.length];
        traces.push({ type: "surface", x: e.X, y: e.Y, z: e.Z, opacity: it[1], showscale: false,
          colorscale: [[0, col], [1, col]], name: o.name + (moving ? " at t = " + it[0].toFixed(2) + " s" : ""),
          showlegend: true, hoverinfo: "name" });
      });
    });
    return Plotly.react("fig-path", traces, {
      title: { text: "tool path among the obstacles (base frame)", font: { size: 13 } },
      scene: { aspectmode: "data", xaxis: { title: { text: "x [m]" } }, yaxis: { title: { text: "y [m]" } },
        zaxis: { title: { text: "z [m]" } } },
      margin: { l: 0, r: 0, t: 40, b: 0 }, legend: { x: 0, y: 1 } }, { displaylogo: false });
  }
  function figClearance(i, t) {
    const traces = D.obstacles.map(function (o, j) {
      return { type: "scatter", mode: "lines", x: t, y: curve(i, "clearance", j), name: o.name,
        line: { color: OBS_COLOURS[j % OBS_COLOURS.length] } };
    });
    const shapes = [{ type: "line", xref: "paper", x0: 0, x1: 1, y0: 0, y1: 0, line: { color: "black" } }];
    if (D.margin) shapes.push({ type: "line", xref: "paper", x0: 0, x1: 1, y0: D.margin, y1: D.margin,
      line: { color: "black", dash: "dash" } });
    return Plotly.react("fig-clearance", traces, {
      title: { text: NOBS ? "clearance to each obstacle (closest collision point; < 0 inside" +
        (D.margin ? "; dashed: the refinement's margin " + D.margin + " m" : "") + ")" : "no obstacles",
        font: { size: 13 } },
      xaxis: { title: { text: "time [s]" } }, yaxis: { title: { text: "signed clearance [m]" } },
      shapes: shapes, margin: { l: 60, r: 20, t: 40, b: 40 } }, { displaylogo: false });
  }
  function figTilt(i, t) {
    if (!D.upright) return Promise.resolve();
    const gd = document.getElementById("fig-tilt");
    gd.hidden = false;
    const from = D.upright.relative_to === "load" ? "the load m (a - g)" : "vertical";
    const b = D.upright.bound_deg;
    return Plotly.react(gd, [{ type: "scatter", mode: "lines", x: t, y: curve(i, "tilt", 0), name: "tilt" }], {
      title: { text: "the kept-upright axis's angle from " + from + " (dashed: the bound " + b + " deg)",
        font: { size: 13 } },
      xaxis: { title: { text: "time [s]" } }, yaxis: { title: { text: "tilt [deg]" }, rangemode: "tozero" },
      shapes: [{ type: "line", xref: "paper", x0: 0, x1: 1, y0: b, y1: b, line: { color: "black", dash: "dash" } }],
      margin: { l: 60, r: 20, t: 40, b: 40 } }, { displaylogo: false });
  }
  function figForces(i, t) {
    const traces = [0, 1].map(function (k) {
      return { type: "scatter", mode: "lines", x: t, y: curve(i, "forces", k), name: "finger " + (k + 1) };
    });
    const shapes = D.f_range.map(function (f) {
      return { type: "line", xref: "paper", x0: 0, x1: 1, y0: f, y1: f, line: { color: "black", dash: "dash" } };
    });
    return Plotly.react("fig-forces", traces, {
      title: { text: "finger forces (dashed: the allowed range " + D.f_range[0] + " to " + D.f_range[1] + " N)",
        font: { size: 13 } },
      xaxis: { title: { text: "time [s]" } }, yaxis: { title: { text: "force [N]" } },
      shapes: shapes, margin: { l: 60, r: 20, t: 40, b: 40 } }, { displaylogo: false });
  }

  // ------------------------------------------------------------------ commands
  function commands(i) {
    const key = M.key[i], run = D.run_arg, out = [];
    if (M.source[i] !== "refined" || key.startsWith("polish:")) {
      out.push("motplan refine " + run + " --member " + key);
      out.push("motplan export " + run + " --member " + key);
    } else if (key.endsWith(":refined")) {
      out.push("motplan export " + run + " --algorithm " + key.split(":")[0] + " --which refined");
    } else {
      out.push("motplan export " + run + " --member " + M.start[i]);
    }
    return out;
  }
  function showCommands(i) {
    const el = document.getElementById("commands");
    el.innerHTML = commands(i).map(function (c, j) {
      return "<div><code id='cmd-" + j + "'>" + esc(c) + "</code><button type='button' data-cmd='" + j +
        "'>copy</button></div>";
    }).join("");
  }
  document.getElementById("commands").addEventListener("click", function (ev) {
    const b = ev.target.closest("button");
    if (!b) return;
    const code = document.getElementById("cmd-" + b.dataset.cmd);
    const text = code.textContent;
    const sel = window.getSelection(), range = document.createRange();
    range.selectNodeContents(code);
    sel.removeAllRanges();
    sel.addRange(range);
    const done = function () { b.textContent = "copied"; };
    if (navigator.clipboard && window.isSecureContext) {
      navigator.clipboard.writeText(text).then(done, function () { b.textContent = "selected: press Ctrl+C"; });
    } else {
      try { document.execCommand("copy"); done(); } catch (e) { b.textContent = "selected: press Ctrl+C"; }
    }
  });

  function choose(i) {
    state.chosen = i;
    const t = times(i);
    const what = M.pick[i] ? "the fuzzy pick, " : "";
    document.getElementById("member-title").textContent = M.key[i] + ": " + what + M.label[i] +
      " (T = " + fmt(M.T[i], 5) + " s; z = " + M.f[i].map(function (v) { return fmt(v, 4); }).join(", ") + ")";
    showCommands(i);
    document.querySelectorAll("#members tbody tr").forEach(function (tr) {
      tr.classList.toggle("chosen", Number(tr.dataset.i) === i);
    });
    return Promise.all([figMotion(i, t), figPath(i, t), figClearance(i, t), figForces(i, t), figTilt(i, t)]);
  }
  window.motplanReport.choose = function (key) {
    const i = M.key.indexOf(key);
    if (i < 0) throw new Error("no member " + key);
    return choose(i);
  };
  window.motplanReport.filtered = function () { return filtered().map(function (i) { return M.key[i]; }); };

  // ------------------------------------------------------------------ boot
  async function boot() {
    const tm = window.motplanReport.timings = {};
    const mark = function (k) { tm[k] = Math.round(performance.now()); };
    header();
    if (typeof DecompressionStream === "undefined") {
      throw new Error("this browser has no DecompressionStream (it needs Chrome or Edge 80+, " +
        "Firefox 113+ or Safari 16.4+)");
    }
    const js = await inflate(document.getElementById("plotly-packed").textContent);
    mark("inflated");
    await loadScript(js);
    mark("plotly");
    await decodeCurves();
    mark("curves");
    await parcoords();
    mark("parcoords");
    tableEvents();
    refresh();
    mark("table");
    let first = M.pick.indexOf(true);
    if (first < 0) first = 0;
    if (N) await choose(first);
    mark("member");
    window.motplanReport.ready = true;
  }
  boot().catch(function (e) {
    window.motplanReport.error = String(e);
    document.getElementById("member-title").textContent = "The report could not start: " + e;
    throw e;
  });
})();
