// Shared by every acrobot page: the data, the scene, the plots and the player.
// Plain JavaScript, no library, nothing fetched: the page works from file://.
"use strict";
const AV = (function () {
  function data() {
    return JSON.parse(document.getElementById("acrobot-data").textContent);
  }

  function el(tag, attrs, children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "text") e.textContent = v;
      else if (k === "class") e.className = v;
      else e.setAttribute(k, v);
    }
    for (const c of children || []) e.appendChild(c);
    return e;
  }

  // Elbow and tip [m] from (θp, θa) [rad]: acrobot.dynamics.tip_position (θp from the upward
  // vertical, counter-clockwise positive; θa relative to the passive link; base at the origin).
  function links(lp, la, thp, tha) {
    const ex = -lp * Math.sin(thp), ey = lp * Math.cos(thp);
    return [ex, ey, ex - la * Math.sin(thp + tha), ey + la * Math.cos(thp + tha)];
  }

  // Index of the last time <= t (0 if t is before the first).
  function bisect(times, t) {
    let lo = 0, hi = times.length - 1;
    if (t >= times[hi]) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid;
    }
    return lo;
  }

  // The Acrobot on a canvas: world [m] -> pixels, y up, the base at the centre.
  class Scene {
    constructor(canvas, reach) {
      this.canvas = canvas;
      this.ctx = canvas.getContext("2d");
      this.scale = canvas.width / 2 / (1.15 * reach);
      this.reach = reach;
      this.last = null;
    }
    px(x, y) {
      return [this.canvas.width / 2 + x * this.scale, this.canvas.height / 2 - y * this.scale];
    }
    // s: {lp, la, thp, tha, t, com: [x, y] | null, trail: [[x, y], ...] | null,
    //     force: [fx, fy] | null, label: string | null}
    draw(s) {
      const c = this.ctx, W = this.canvas.width, H = this.canvas.height;
      c.clearRect(0, 0, W, H);
      c.fillStyle = "#ffffff";
      c.fillRect(0, 0, W, H);
      c.strokeStyle = "#e4e4e4";
      c.lineWidth = 1;
      for (let g = -2; g <= 2; g += 0.5) {  // grid every 0.5 m
        const [gx] = this.px(g, 0), [, gy] = this.px(0, g);
        c.beginPath(); c.moveTo(gx, 0); c.lineTo(gx, H); c.stroke();
        c.beginPath(); c.moveTo(0, gy); c.lineTo(W, gy); c.stroke();
      }
      const drawn = { t: s.t, elbow: null, tip: null, com: null };
      if (Number.isFinite(s.thp) && Number.isFinite(s.tha)) {
        const [ex, ey, tx, ty] = links(s.lp, s.la, s.thp, s.tha);
        const b = this.px(0, 0), e = this.px(ex, ey), p = this.px(tx, ty);
        if (s.trail && s.trail.length > 1) {
          c.strokeStyle = "rgba(214,39,40,0.4)"; c.lineWidth = 1;
          c.beginPath();
          s.trail.forEach(([x, y], i) => { const q = this.px(x, y); i ? c.lineTo(q[0], q[1]) : c.moveTo(q[0], q[1]); });
          c.stroke();
        }
        c.strokeStyle = "#1f77b4"; c.lineWidth = 7; c.lineCap = "round";
        c.beginPath(); c.moveTo(b[0], b[1]); c.lineTo(e[0], e[1]); c.lineTo(p[0], p[1]); c.stroke();
        c.fillStyle = "#1f77b4";
        for (const q of [e, p]) { c.beginPath(); c.arc(q[0], q[1], 6, 0, 2 * Math.PI); c.fill(); }
        drawn.elbow = [ex, ey]; drawn.tip = [tx, ty];
        drawn.px = { base: b, elbow: e, tip: p };
        if (s.com) {  // the equivalent pendulum: base to CoM, length rs, angle θs
          const m = this.px(s.com[0], s.com[1]);
          c.strokeStyle = "#d62728"; c.lineWidth = 2; c.setLineDash([7, 5]);
          c.beginPath(); c.moveTo(b[0], b[1]); c.lineTo(m[0], m[1]); c.stroke();
          c.setLineDash([]);
          c.lineWidth = 3;
          c.beginPath(); c.moveTo(m[0] - 6, m[1] - 6); c.lineTo(m[0] + 6, m[1] + 6);
          c.moveTo(m[0] - 6, m[1] + 6); c.lineTo(m[0] + 6, m[1] - 6); c.stroke();
          drawn.com = [s.com[0], s.com[1]];
          drawn.px.com = m;
        }
        if (s.force) {  // the push, an arrow whose head is at the tip
          const f = Math.hypot(s.force[0], s.force[1]);
          if (f > 0) {
            const L = 0.25 * this.reach, ux = s.force[0] / f, uy = s.force[1] / f;
            const a = this.px(tx - L * ux, ty - L * uy);
            c.strokeStyle = "#ff7f0e"; c.fillStyle = "#ff7f0e"; c.lineWidth = 3;
            c.beginPath(); c.moveTo(a[0], a[1]); c.lineTo(p[0], p[1]); c.stroke();
            const ang = Math.atan2(p[1] - a[1], p[0] - a[0]);
            c.beginPath(); c.moveTo(p[0], p[1]);
            c.lineTo(p[0] - 12 * Math.cos(ang - 0.4), p[1] - 12 * Math.sin(ang - 0.4));
            c.lineTo(p[0] - 12 * Math.cos(ang + 0.4), p[1] - 12 * Math.sin(ang + 0.4));
            c.fill();
          }
        }
      } else {
        c.fillStyle = "#7f0000"; c.font = "14px sans-serif";
        c.fillText("diverged", 12, H - 14);
      }
      c.fillStyle = "#000"; c.beginPath();  // the passive joint
      const b = this.px(0, 0);
      c.moveTo(b[0], b[1]); c.lineTo(b[0] - 9, b[1] + 14); c.lineTo(b[0] + 9, b[1] + 14); c.fill();
      c.font = "14px monospace";
      c.fillText("t = " + s.t.toFixed(2) + " s", 10, 20);
      if (s.label) { c.font = "12px sans-serif"; c.fillText(s.label, 10, 38); }
      this.last = drawn;
    }
  }

  // Round tick values covering [lo, hi] (steps 1, 2 or 5 x 10^k, about n of them) and the
  // number of decimals that labels them all alike.
  function niceTicks(lo, hi, n) {
    const span = hi - lo;
    if (!(span > 0)) return { ticks: [lo], digits: 2 };
    const raw = span / (n || 5), mag = Math.pow(10, Math.floor(Math.log10(raw))), f = raw / mag;
    const step = (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
    const ticks = [];
    for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * span; v += step) {
      ticks.push(Math.abs(v) < 1e-9 * step ? 0 : v);
    }
    return { ticks, digits: Math.max(0, -Math.floor(Math.log10(step) + 1e-9)) };
  }

  // A time plot on a canvas: series against t, a shaded window, a cursor; click to seek.
  // The series' names sit in a strip above the frame (never over a curve); both axes carry
  // round ticks with light grid lines.
  class Plot {
    constructor(canvas, opts, onSeek) {
      this.canvas = canvas; this.opts = opts;
      this.ctx = canvas.getContext("2d");
      this.m = { l: 52, r: 12, t: 20, b: 20 };
      const t = opts.t;
      this.t0 = t[0]; this.t1 = t[t.length - 1] > t[0] ? t[t.length - 1] : t[0] + 1;
      let lo = Infinity, hi = -Infinity;
      for (const s of opts.series) for (const v of s.y) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      if (opts.hline !== null && opts.hline !== undefined) { lo = Math.min(lo, opts.hline); hi = Math.max(hi, opts.hline); }
      if (!Number.isFinite(lo)) { lo = -1; hi = 1; }
      if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
      const pad = 0.06 * (hi - lo);
      this.lo = lo - pad; this.hi = hi + pad;
      this.background = null;
      this.render();
      canvas.addEventListener("click", (ev) => {
        const r = canvas.getBoundingClientRect();
        const x = (ev.clientX - r.left) * canvas.width / r.width;
        onSeek(this.t0 + (x - this.m.l) / (canvas.width - this.m.l - this.m.r) * (this.t1 - this.t0));
      });
    }
    X(t) { return this.m.l + (t - this.t0) / (this.t1 - this.t0) * (this.canvas.width - this.m.l - this.m.r); }
    Y(v) { return this.m.t + (this.hi - v) / (this.hi - this.lo) * (this.canvas.height - this.m.t - this.m.b); }
    render() {
      const c = this.ctx, W = this.canvas.width, H = this.canvas.height, o = this.opts;
      c.fillStyle = "#fff"; c.fillRect(0, 0, W, H);
      if (o.shade) {
        c.fillStyle = "rgba(255,127,14,0.18)";
        const a = this.X(Math.max(o.shade[0], this.t0)), b = this.X(Math.min(o.shade[1], this.t1));
        c.fillRect(a, this.m.t, Math.max(b - a, 1), H - this.m.t - this.m.b);
      }
      c.font = "11px sans-serif";
      const yt = niceTicks(this.lo, this.hi, 4), xt = niceTicks(this.t0, this.t1, 8);
      c.strokeStyle = "#eee"; c.lineWidth = 1; c.fillStyle = "#333";
      c.textAlign = "right"; c.textBaseline = "middle";
      this.yTicks = yt.ticks;
      for (const v of yt.ticks) {
        const Y = this.Y(v);
        c.beginPath(); c.moveTo(this.m.l, Y); c.lineTo(W - this.m.r, Y); c.stroke();
        c.fillText(v.toFixed(yt.digits), this.m.l - 4, Y);
      }
      c.textAlign = "center"; c.textBaseline = "top";
      this.xTicks = xt.ticks;
      xt.ticks.forEach((v, i) => {
        const X = this.X(v);
        c.beginPath(); c.moveTo(X, this.m.t); c.lineTo(X, H - this.m.b); c.stroke();
        c.fillText(v.toFixed(xt.digits) + (i === xt.ticks.length - 1 ? " s" : ""), X, H - this.m.b + 3);
      });
      c.textAlign = "left"; c.textBaseline = "alphabetic";
      c.strokeStyle = "#888";
      c.strokeRect(this.m.l, this.m.t, W - this.m.l - this.m.r, H - this.m.t - this.m.b);
      if (o.hline !== null && o.hline !== undefined) {
        c.strokeStyle = "#999"; c.setLineDash([4, 4]);
        c.beginPath(); c.moveTo(this.m.l, this.Y(o.hline)); c.lineTo(W - this.m.r, this.Y(o.hline)); c.stroke();
        c.setLineDash([]);
      }
      o.series.forEach((s, k) => {
        c.strokeStyle = s.colour; c.lineWidth = 1.5; c.beginPath();
        let pen = false;
        for (let i = 0; i < o.t.length; i++) {
          const v = s.y[i];
          if (v === null) { pen = false; continue; }
          const X = this.X(o.t[i]), Y = this.Y(v);
          pen ? c.lineTo(X, Y) : c.moveTo(X, Y); pen = true;
        }
        c.stroke();
      });
      let lx = this.m.l;  // the names, in the strip above the frame
      c.font = "12px sans-serif";
      for (const s of o.series) {
        c.fillStyle = s.colour; c.fillText(s.label, lx, this.m.t - 6);
        lx += c.measureText(s.label).width + 16;
      }
      this.background = c.getImageData(0, 0, W, H);
    }
    cursor(t) {
      const c = this.ctx;
      c.putImageData(this.background, 0, 0);
      const X = this.X(t);
      c.strokeStyle = "#000"; c.lineWidth = 1;
      c.beginPath(); c.moveTo(X, this.m.t); c.lineTo(X, this.canvas.height - this.m.b); c.stroke();
      this.cursorX = X;
    }
  }

  // Play/pause, speed and a time scrubber over a list of frame times.
  class Player {
    constructor(root, onFrame) {
      this.onFrame = onFrame;
      this.times = [0];
      this.frame = 0; this.playing = false; this.speed = 1; this.simT = 0; this.stamp = null;
      this.button = el("button", { id: "play", text: "Play", type: "button" });
      this.speedSel = el("select", { id: "speed", title: "simulated seconds per second" },
        [0.1, 0.25, 0.5, 1, 2, 4, 8].map((v) => el("option", { value: String(v), text: v + "×" })));
      this.speedSel.value = "1";
      this.scrub = el("input", { id: "scrubber", type: "range", min: "0", max: "0", step: "1", value: "0" });
      this.clock = el("span", { id: "clock", class: "clock", text: "" });
      root.appendChild(el("div", { class: "controls" }, [this.button, el("label", { text: " speed " }, [this.speedSel]), this.scrub, this.clock]));
      this.button.addEventListener("click", () => (this.playing ? this.pause() : this.play()));
      this.speedSel.addEventListener("change", () => { this.speed = parseFloat(this.speedSel.value); });
      this.scrub.addEventListener("input", () => { this.pause(); this.seek(parseInt(this.scrub.value, 10)); });
      this.tick = this.tick.bind(this);
    }
    load(times) {
      this.pause();
      this.times = times;
      this.scrub.max = String(times.length - 1);
      this.seek(0);
    }
    seek(i) {
      this.frame = Math.max(0, Math.min(i, this.times.length - 1));
      this.simT = this.times[this.frame];
      this.scrub.value = String(this.frame);
      this.clock.textContent = "t = " + this.simT.toFixed(2) + " s";
      this.onFrame(this.frame);
    }
    seekTime(t) { this.pause(); this.seek(bisect(this.times, t)); }
    play() {
      if (this.frame >= this.times.length - 1) this.seek(0);
      this.playing = true; this.stamp = null; this.button.textContent = "Pause";
      requestAnimationFrame(this.tick);
    }
    pause() { this.playing = false; this.button.textContent = "Play"; }
    tick(now) {
      if (!this.playing) return;
      if (this.stamp !== null) {
        this.simT += (now - this.stamp) / 1000 * this.speed;
        const i = bisect(this.times, this.simT);
        if (i !== this.frame) {
          this.frame = i; this.scrub.value = String(i);
          this.clock.textContent = "t = " + this.times[i].toFixed(2) + " s";
          this.onFrame(i);
        }
        if (i >= this.times.length - 1) { this.pause(); return; }
      }
      this.stamp = now;
      requestAnimationFrame(this.tick);
    }
  }

  function header(root, d) {
    root.appendChild(el("h1", { text: d.title }));
    root.appendChild(el("div", { class: "lines" }, d.lines.map((s) => el("div", { text: s }))));
  }

  return { data, el, links, bisect, niceTicks, Scene, Plot, Player, header };
})();
