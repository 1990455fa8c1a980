// The book's explorers: figures the reader can move, computed in the page
// exactly as the library computes them.
//
// `{{explorer ID}}` leaves a hidden container `#explorer-ID` holding the
// data the report wrote for it (`generated/ID-explorer.json`, inline). This
// script reads them, offers the computation as `window.rlbook.ID(params)`
// (the browser tests compare it with the library), and draws the explorer
// in the look of the book's figures: the same size, margins, palette,
// fonts, dashes and grid. Without this script the container stays hidden
// and the static figures beside it stand in; print hides it
// (theme/explorer.css). Plain JavaScript, no library, nothing fetched.
(function () {
  "use strict";

  const SVG = "http://www.w3.org/2000/svg";
  // The figures' mesh: light lines at a tenth of the tick step, the ticks'
  // own lines in black at this opacity.
  const MINOR = 10;
  const MAJOR_OPACITY = 0.2;
  const rlbook = (window.rlbook = window.rlbook || {});
  const loaded = {};

  /** The data of explorer `id`, parsed once; null when the page has none. */
  function data(id) {
    if (!(id in loaded)) {
      const el = document.querySelector("#explorer-" + id + " script.explorer-data");
      loaded[id] = el ? JSON.parse(el.textContent) : null;
    }
    return loaded[id];
  }

  function need(id) {
    const d = data(id);
    if (!d) throw new Error("this page has no " + id + " explorer");
    return d;
  }

  // ---------------------------------------------------------------- DMP

  /** `crate::linalg::dot` over `lo..hi`: four partial sums, then the rest. */
  function dot(a, b, lo, hi) {
    const n = hi - lo;
    const full = n - (n % 4);
    let rest = 0;
    for (let i = full; i < n; i++) rest += a[lo + i] * b[lo + i];
    let s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    for (let i = 0; i < full; i += 4) {
      const k = lo + i;
      s0 += a[k] * b[k];
      s1 += a[k + 1] * b[k + 1];
      s2 += a[k + 2] * b[k + 2];
      s3 += a[k + 3] * b[k + 3];
    }
    return s0 + s1 + (s2 + s3) + rest;
  }

  /**
   * `DmpBasis::psi_into`: the normalized features at phase `z` into `psi`,
   * exponents shifted by their maximum, those below `negligible` left out.
   * Returns the window [lo, hi) outside which every entry is 0.
   */
  function psiInto(d, z, psi) {
    const c = d.centres, h = d.widths, n = c.length;
    let top = -Infinity;
    for (let i = 0; i < n; i++) {
      const dz = z - c[i];
      psi[i] = -h[i] * (dz * dz);
      if (psi[i] > top) top = psi[i];
    }
    let total = 0, lo = n, hi = 0;
    for (let i = 0; i < n; i++) {
      const shifted = psi[i] - top;
      if (shifted < d.negligible) {
        psi[i] = 0;
      } else {
        psi[i] = Math.exp(shifted);
        total += psi[i];
        if (i < lo) lo = i;
        hi = i + 1;
      }
    }
    const scale = z / total;
    for (let i = lo; i < hi; i++) psi[i] *= scale;
    return [lo, hi];
  }

  /**
   * `Dmp::rollout` of the trained DMP with goal `goal` and time scale `tau`
   * from `start` at rest: the Euler phase, the forcing term, the controller
   * of Eq. (1), and the position stepped by the old velocity.
   */
  function dmpRollout(d, goal, tau, start) {
    const n = d.n_steps, dof = goal.length, dt = d.dt;
    const { alpha, beta } = d;
    const t = new Array(n), q = [], qdd = [];
    for (let j = 0; j < dof; j++) {
      q.push(new Array(n));
      qdd.push(new Array(n));
    }
    const qk = start.slice(), qdk = new Array(dof).fill(0);
    const psi = new Array(d.centres.length).fill(0);
    const acc = new Array(dof);
    let z = 1;
    for (let k = 0; k < n; k++) {
      const [lo, hi] = psiInto(d, z, psi);
      for (let j = 0; j < dof; j++) {
        const f = dot(d.weights[j], psi, lo, hi);
        acc[j] = tau * tau * (alpha * (beta * (goal[j] - qk[j]) - qdk[j] / tau) + f);
      }
      for (let j = 0; j < dof; j++) {
        q[j][k] = qk[j];
        qdd[j][k] = acc[j];
        qk[j] += dt * qdk[j];
        qdk[j] += dt * acc[j];
      }
      t[k] = dt + k * dt;
      z -= d.alpha_z * z * tau * dt;
    }
    return { t, q, qdd };
  }

  function dmpParams(d, p) {
    p = p || {};
    return {
      goal: (p.goal || d.goal).map(Number),
      tau: p.tau === undefined ? d.tau : Number(p.tau),
      start: (p.start || d.start).map(Number),
    };
  }

  /** `{goal: [g1, g2], tau, start: [q1, q2]}` → `{t, q}`; missing fields are the homework's. */
  rlbook.dmp = function (params) {
    const d = need("dmp");
    const p = dmpParams(d, params);
    const r = dmpRollout(d, p.goal, p.tau, p.start);
    return { t: r.t, q: r.q };
  };

  /** `settle_time`: seconds after which |q − goal| stays within the band, or null. */
  function settleTime(t, q, start, goal, fraction) {
    const band = fraction * Math.abs(goal - start);
    let k = q.length - 1;
    while (k >= 0 && !(Math.abs(q[k] - goal) > band)) k--;
    if (k < 0) return 0;
    return k + 1 < q.length ? t[k + 1] - t[0] : null;
  }

  // ------------------------------------------------------------- drawing

  function el(name, attrs, parent) {
    const e = document.createElementNS(SVG, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }

  function html(name, attrs, parent, text) {
    const e = document.createElement(name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }

  /** A true minus sign, never "−0". */
  function fixed(v, decimals) {
    let s = v.toFixed(decimals);
    if (Number(s) === 0) s = (0).toFixed(decimals);
    return s.replace("-", "\u2212");
  }

  /** About `count` round tick values over [lo, hi], and their decimals. */
  function ticks(lo, hi, count) {
    const raw = (hi - lo) / count;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw);
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) out.push(v);
    return { values: out, step, decimals: Math.max(0, -Math.floor(Math.log10(step) + 1e-9)) };
  }

  /**
   * One set of axes in the look of the book's figures: `layers` are
   * `{x, y, style}` lines, `{x, lower, upper, color}` bands, and
   * `{level, style}` horizontal references; `legend` is `[label, style]`.
   */
  class Plot {
    constructor(parent, look, xLabel, yLabel, legend, description) {
      this.look = look;
      const rows = Math.ceil(legend.length / 2);
      this.height = look.axes_height + 12 + rows * 22;
      this.svg = el("svg", {
        viewBox: "0 0 " + look.width + " " + this.height,
        class: "explorer-plot",
        "font-family": "sans-serif",
        "font-size": look.text_px,
        role: "img",
        "aria-label": yLabel + " against " + xLabel + ": " + description,
      }, parent);
      el("rect", { width: look.width, height: this.height, fill: "white" }, this.svg);
      this.area = {
        x0: look.y_label_area,
        x1: look.width - look.margin_right,
        y0: look.margin_top,
        y1: look.axes_height - look.x_label_area,
      };
      this.grid = el("g", {}, this.svg);
      this.layers = el("g", {}, this.svg);
      this.over = el("g", {}, this.svg);
      const a = this.area;
      el("text", { x: (a.x0 + a.x1) / 2, y: look.axes_height - 6, "text-anchor": "middle" }, this.svg)
        .textContent = xLabel;
      el("text", {
        transform: "translate(14," + (a.y0 + a.y1) / 2 + ") rotate(-90)",
        "text-anchor": "middle",
      }, this.svg).textContent = yLabel;
      legend.forEach(([label, style], i) => {
        const x = 20 + (i % 2) * (look.width / 2), y = look.axes_height + 16 + Math.floor(i / 2) * 22;
        el("line", Object.assign({ x1: x, x2: x + 26, y1: y, y2: y }, this.stroke(style)), this.svg);
        el("text", { x: x + 34, y: y + 5 }, this.svg).textContent = label;
      });
    }

    stroke(style) {
      const look = this.look;
      const s = {
        stroke: style.color === null ? look.grey : look.palette[style.color % look.palette.length],
        "stroke-width": style.width || look.line_width,
        fill: "none",
      };
      if (style.dotted) s["stroke-dasharray"] = look.dot.join(" ");
      else if (style.dashed) s["stroke-dasharray"] = look.dash.join(" ");
      return s;
    }

    /** Draws `layers` on axes fitted to them (the vertical range padded by 5 %). */
    draw(x0, x1, layers, fixedY) {
      let lo = Infinity, hi = -Infinity;
      const take = (v) => { if (v < lo) lo = v; if (v > hi) hi = v; };
      for (const l of layers) {
        if (l.y) l.y.forEach(take);
        if (l.lower) { l.lower.forEach(take); l.upper.forEach(take); }
        if (l.level !== undefined) take(l.level);
      }
      if (fixedY) { lo = fixedY[0]; hi = fixedY[1]; }
      else {
        const pad = 0.05 * (hi - lo || 1);
        lo -= pad; hi += pad;
      }
      const a = this.area;
      const sx = (v) => a.x0 + ((v - x0) / (x1 - x0)) * (a.x1 - a.x0);
      const sy = (v) => a.y1 - ((v - lo) / (hi - lo)) * (a.y1 - a.y0);
      this.x = { sx, sy, x0, x1, lo, hi };
      this.axes(x0, x1, lo, hi, sx, sy);
      const g = this.layers;
      g.textContent = "";
      for (const l of layers) {
        if (l.lower) {
          let d = "M";
          for (let k = 0; k < l.x.length; k++) d += sx(l.x[k]).toFixed(1) + "," + sy(l.upper[k]).toFixed(1) + " ";
          for (let k = l.x.length - 1; k >= 0; k--) d += sx(l.x[k]).toFixed(1) + "," + sy(l.lower[k]).toFixed(1) + " ";
          el("path", {
            d: d + "Z",
            fill: this.look.palette[l.color % this.look.palette.length],
            "fill-opacity": this.look.band_opacity,
            stroke: "none",
          }, g);
        } else if (l.level !== undefined) {
          const y = sy(l.level).toFixed(1);
          el("line", Object.assign({ x1: a.x0, x2: a.x1, y1: y, y2: y }, this.stroke(l.style)), g);
        } else {
          el("path", Object.assign({ d: path(l.x, l.y, sx, sy) }, this.stroke(l.style)), g);
        }
      }
    }

    /** Grid, axis lines, ticks and their labels, as plotters draws them for the figures. */
    axes(x0, x1, lo, hi, sx, sy) {
      const g = this.grid, a = this.area, look = this.look;
      g.textContent = "";
      const xt = ticks(x0, x1, look.ticks), yt = ticks(lo, hi, look.ticks);
      const minor = (t, from, to, line) => {
        const step = t.step / MINOR;
        for (let v = Math.ceil(from / step) * step; v <= to; v += step) line(v);
      };
      minor(xt, x0, x1, (v) => {
        const x = sx(v).toFixed(1);
        el("line", { x1: x, x2: x, y1: a.y0, y2: a.y1, stroke: look.grid }, g);
      });
      minor(yt, lo, hi, (v) => {
        const y = sy(v).toFixed(1);
        el("line", { x1: a.x0, x2: a.x1, y1: y, y2: y, stroke: look.grid }, g);
      });
      for (const v of xt.values) {
        const x = sx(v).toFixed(1);
        el("line", { x1: x, x2: x, y1: a.y0, y2: a.y1, stroke: "black", "stroke-opacity": MAJOR_OPACITY }, g);
        el("line", { x1: x, x2: x, y1: a.y1, y2: a.y1 + 5, stroke: "black" }, g);
        el("text", { x, y: a.y1 + 22, "text-anchor": "middle" }, g).textContent = fixed(v, xt.decimals);
      }
      for (const v of yt.values) {
        const y = sy(v).toFixed(1);
        el("line", { x1: a.x0, x2: a.x1, y1: y, y2: y, stroke: "black", "stroke-opacity": MAJOR_OPACITY }, g);
        el("line", { x1: a.x0 - 5, x2: a.x0, y1: y, y2: y, stroke: "black" }, g);
        el("text", { x: a.x0 - 9, y: Number(y) + 5, "text-anchor": "end" }, g).textContent = fixed(v, yt.decimals);
      }
      el("line", { x1: a.x0, x2: a.x0, y1: a.y0, y2: a.y1, stroke: "black" }, g);
      el("line", { x1: a.x0, x2: a.x1, y1: a.y1, y2: a.y1, stroke: "black" }, g);
    }
  }

  /** An SVG path through the points, one per pixel column at most. */
  function path(x, y, sx, sy) {
    let d = "", last = -Infinity;
    for (let k = 0; k < x.length; k++) {
      const px = sx(x[k]);
      if (k > 0 && k < x.length - 1 && px - last < 0.5) continue;
      d += (d ? "L" : "M") + px.toFixed(1) + "," + sy(y[k]).toFixed(2);
      last = px;
    }
    return d;
  }

  let uid = 0;

  /** A labelled range input with its value shown beside it. */
  function slider(parent, label, range, step, value, unit, onInput) {
    const id = "explorer-input-" + ++uid;
    const row = html("div", { class: "explorer-slider" }, parent);
    html("label", { for: id }, row, label);
    const input = html("input", {
      type: "range", id, min: range[0], max: range[1], step, value,
    }, row);
    const out = html("output", { for: id }, row);
    const show = () => { out.textContent = fixed(Number(input.value), 2) + (unit ? " " + unit : ""); };
    show();
    input.addEventListener("input", () => { show(); onInput(); });
    return {
      input,
      get value() { return Number(input.value); },
      set value(v) { input.value = v; show(); },
    };
  }

  // ------------------------------------------------------- DMP explorer

  function dmpExplorer(root) {
    const d = need("dmp");
    const look = d.look;
    const note = document.querySelector('.explorer-note[data-explorer="dmp"]');
    const controls = html("div", { class: "explorer-controls" }, root);
    const redraw = () => explorer.redraw();
    const group = (title) => {
      const f = html("fieldset", {}, controls);
      html("legend", {}, f, title);
      return f;
    };
    const goalBox = group("Goal g");
    const goal = d.goal.map((g, j) =>
      slider(goalBox, d.y_labels[j].split(" ")[0], d.goal_range[j], d.step, g, "rad", redraw));
    const tauBox = group("Time scale");
    const tau = slider(tauBox, "\u03c4", d.tau_range, d.step, d.tau, "", redraw);
    const startBox = group("Start (at rest)");
    const start = d.start.map((s, j) =>
      slider(startBox, d.y_labels[j].split(" ")[0], d.start_range[j], d.step, s, "rad", redraw));
    const cases = html("div", { class: "explorer-cases", role: "group", "aria-label": "The homework's cases" }, root);
    html("span", {}, cases, "Reset to: ");
    for (const c of d.cases) {
      const b = html("button", { type: "button" }, cases, c.label);
      b.addEventListener("click", () => {
        c.goal.forEach((g, j) => { goal[j].value = g; });
        tau.value = c.tau;
        c.start.forEach((s, j) => { start[j].value = s; });
        redraw();
      });
    }
    const readout = html("div", { class: "explorer-readout", "aria-live": "polite" }, root);
    const plots = html("div", { class: "explorer-plots" }, root);
    const legend = [
      ["demonstration", { color: 0 }],
      ["DMP rollout", { color: 1, dashed: true }],
      ["goal", { color: null, dotted: true, width: 1 }],
    ];
    const axes = d.y_labels.map((y) => new Plot(plots, look, d.x_label, y, legend,
      "the demonstration and the DMP rolled out with the goal, time scale and start set above"));

    const explorer = {
      params() {
        return {
          goal: goal.map((s) => s.value),
          tau: tau.value,
          start: start.map((s) => s.value),
        };
      },
      redraw() {
        const p = explorer.params();
        const r = dmpRollout(d, p.goal, p.tau, p.start);
        const t0 = r.t[0], t1 = r.t[r.t.length - 1];
        axes.forEach((plot, j) => plot.draw(t0, t1, [
          { x: d.demo.t, y: d.demo.q[j], style: { color: 0 } },
          { x: r.t, y: r.q[j], style: { color: 1, dashed: true } },
          { level: p.goal[j], style: { color: null, dotted: true, width: 1 } },
        ]));
        const last = r.t.length - 1;
        let dist = 0;
        const peak = [], settle = [];
        r.q.forEach((q, j) => {
          dist += (q[last] - p.goal[j]) ** 2;
          peak.push(r.qdd[j].reduce((m, v) => Math.max(m, Math.abs(v)), 0));
          settle.push(settleTime(r.t, q, q[0], p.goal[j], d.settle_fraction));
        });
        const sub = (j) => d.y_labels[j].split(" ")[0];
        const done = settle.every((s) => s !== null);
        readout.textContent = "";
        const line = (label, value) => {
          const p = html("p", {}, readout);
          html("strong", {}, p, label + ": ");
          p.appendChild(document.createTextNode(value));
        };
        line("final distance to the goal", fixed(Math.sqrt(dist), 4) + " rad");
        line("peak acceleration", peak.map((a, j) => sub(j) + " " + fixed(a, 1)).join(", ") + " rad/s\u00b2");
        line("finished within the horizon",
          (done ? "yes" : "no") + " (" + settle.map((s, j) =>
            sub(j) + (s === null ? " not settled" : " settles at " + fixed(s, 2) + " s")).join(", ") + ")");
        return r;
      },
    };
    explorer.redraw();
    if (note) note.hidden = false;
    return explorer;
  }

  const builders = { dmp: dmpExplorer };
  rlbook.explorers = rlbook.explorers || {};

  function init() {
    for (const root of document.querySelectorAll("div.explorer[data-explorer]")) {
      const id = root.dataset.explorer;
      if (!builders[id] || rlbook.explorers[id]) continue;
      root.hidden = false;
      rlbook.explorers[id] = builders[id](root);
    }
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init);
  else init();
})();
