// The maps page: basin maps (one per velocity slice or controller); hover a cell for its
// initial state and outcome, click it to play its run in the scene below the maps.
(function () {
  const d = AV.data();
  const root = document.getElementById("app");
  AV.header(root, d);
  const key = AV.el("div", { class: "key" });
  const bar = AV.el("canvas", { width: "160", height: "14" });
  const bc = bar.getContext("2d");
  d.palette.forEach((c, i) => { bc.fillStyle = c; bc.fillRect(i * 160 / d.palette.length, 0, 160 / d.palette.length + 1, 14); });
  const sw = (c) => AV.el("span", { class: "swatch", style: "background:" + c });
  key.append("settle time 0 s ", bar, " " + d.t_final + " s", sw(d.colours.not_converged), "not converged",
             sw(d.colours.diverged), "diverged", AV.el("b", { text: "×" }), "helicopter (|Δθa| > 2π, not diverged; a black dot on dense maps)");
  root.appendChild(key);
  const mapsDiv = AV.el("div", { class: "maps" });
  const stage = AV.el("div", { class: "stage" });
  root.appendChild(AV.el("div", { class: "row" }, [mapsDiv, stage]));
  const tooltip = AV.el("div", { class: "tooltip", id: "tooltip" });
  document.body.appendChild(tooltip);

  function decode(b64) {
    const bin = atob(b64), n = bin.length >> 1, view = new DataView(new ArrayBuffer(bin.length));
    for (let i = 0; i < bin.length; i++) view.setUint8(i, bin.charCodeAt(i));
    const out = new Float64Array(n);
    for (let i = 0; i < n; i++) {
      const v = view.getInt16(2 * i, true);
      out[i] = v === d.angle_missing ? NaN : v / d.angle_scale;
    }
    return out;
  }

  function outcome(P, row) {
    const s = P.status[row];
    let txt = s === "1" ? "converged, settled at t = " + P.settle[row].toFixed(2) + " s"
      : s === "2" ? "diverged" + (P.tdiv && P.tdiv[row] !== null ? " at t = " + P.tdiv[row].toFixed(2) + " s" : "")
      : "not converged in " + d.t_final + " s";
    if (P.heli[row] === "1" && s !== "2") txt += ", helicopter";  // as the tables count it
    return txt;
  }

  // Margins of a map canvas [px] around its cells: the axes' ticks and names.
  const ML = 44, MB = 34, MT = 6, MR = 10;
  const panels = d.panels.map((P, k) => {
    const np = P.thp.length, na = P.tha.length;
    const cs = Math.max(3, Math.floor(360 / Math.max(np, na)));
    const canvas = AV.el("canvas", { id: "map-" + k, width: String(ML + cs * np + MR), height: String(MT + cs * na + MB) });
    const c = canvas.getContext("2d");
    c.fillStyle = "#fff"; c.fillRect(0, 0, canvas.width, canvas.height);
    c.save(); c.translate(ML, MT);
    const rows = P.replay ? new Map(P.replay.rows.map((r, j) => [r, j])) : new Map();
    const angles = P.replay ? decode(P.replay.angles) : null;
    for (let ip = 0; ip < np; ip++) for (let ia = 0; ia < na; ia++) {
      const row = ip * na + ia, s = P.status[row];
      c.fillStyle = s === "1" ? d.palette[Math.min(d.palette.length - 1, Math.floor(P.settle[row] / d.t_final * d.palette.length))]
        : s === "2" ? d.colours.diverged : d.colours.not_converged;
      c.fillRect(ip * cs, (na - 1 - ia) * cs, cs, cs);
      if (P.heli[row] === "1" && s !== "2") {  // a diverged run counts as diverged only
        c.strokeStyle = "#000"; c.fillStyle = "#000"; c.lineWidth = 1;
        const w = Math.min(cs * 0.35, 9);  // a small ×: the cell's colour shows around it
        const x0 = ip * cs + (cs - w) / 2, y0 = (na - 1 - ia) * cs + (cs - w) / 2;
        if (cs >= 8) {
          c.beginPath(); c.moveTo(x0, y0); c.lineTo(x0 + w, y0 + w); c.moveTo(x0, y0 + w); c.lineTo(x0 + w, y0); c.stroke();
        } else {
          c.fillRect(ip * cs + cs / 2 - 0.5, (na - 1 - ia) * cs + cs / 2 - 0.5, 1, 1);
        }
      }
    }
    const step = (v) => (v.length > 1 ? v[1] - v[0] : 1);
    const degs = (v) => (v * 180 / Math.PI).toFixed(1);  // the command line's unit, deg/s
    const range = (v) => "[" + (v[0] - step(v) / 2).toFixed(1) + ", " + (v[v.length - 1] + step(v) / 2).toFixed(1) + "]°";
    const sub = P.replay ? (P.replay.rows.length === np * na ? "click a cell to play its run"
      : "click a cell to play its run (" + P.replay.rows.length + " of " + np * na + " cells embedded, marked ·)") : "no runs embedded";
    if (P.replay && P.replay.rows.length < np * na) {
      c.fillStyle = "rgba(255,255,255,0.9)";
      for (const r of P.replay.rows) {
        const ip = Math.floor(r / na), ia = r % na;
        c.fillRect(ip * cs + cs / 2 - 1, (na - 1 - ia) * cs + cs / 2 - 1, 2, 2);
      }
    }
    c.restore();
    // the axes: round ticks in degrees at the cells' positions (cells centred on the points)
    const x0 = P.thp[0] - step(P.thp) / 2, x1 = P.thp[np - 1] + step(P.thp) / 2;
    const y0 = P.tha[0] - step(P.tha) / 2, y1 = P.tha[na - 1] + step(P.tha) / 2;
    const W = cs * np, H = cs * na;
    c.strokeStyle = "#888"; c.lineWidth = 1; c.strokeRect(ML - 0.5, MT - 0.5, W + 1, H + 1);
    c.fillStyle = "#333"; c.strokeStyle = "#333"; c.font = "11px sans-serif";
    c.textAlign = "center"; c.textBaseline = "top";
    for (const v of AV.niceTicks(x0, x1, 6).ticks) {
      const X = ML + (v - x0) / (x1 - x0) * W;
      c.beginPath(); c.moveTo(X, MT + H); c.lineTo(X, MT + H + 4); c.stroke();
      c.fillText(v.toFixed(0), X, MT + H + 5);
    }
    c.fillText("initial θp [deg]", ML + W / 2, MT + H + 19);
    c.textAlign = "right"; c.textBaseline = "middle";
    for (const v of AV.niceTicks(y0, y1, 6).ticks) {
      const Y = MT + (y1 - v) / (y1 - y0) * H;
      c.beginPath(); c.moveTo(ML - 4, Y); c.lineTo(ML, Y); c.stroke();
      c.fillText(v.toFixed(0), ML - 6, Y);
    }
    c.save(); c.translate(10, MT + H / 2); c.rotate(-Math.PI / 2);
    c.textAlign = "center"; c.fillText("initial θa [deg]", 0, 0); c.restore();
    c.textAlign = "left"; c.textBaseline = "alphabetic";
    mapsDiv.appendChild(AV.el("div", { class: "panel" }, [
      AV.el("h2", { text: P.name + ": " + P.label + " — converged " + (100 * P.converged_fraction).toFixed(1) + "%" }),
      canvas,
      AV.el("div", { text: "θp " + range(P.thp) + ", θa " + range(P.tha) + ", rates (" + degs(P.rates[0]) + ", " + degs(P.rates[1]) + ")°/s; " + sub }),
    ]));
    function cellAt(ev) {
      const r = canvas.getBoundingClientRect();
      const x = (ev.clientX - r.left) * canvas.width / r.width - ML;
      const y = (ev.clientY - r.top) * canvas.height / r.height - MT;
      const ip = Math.floor(x / cs), ia = na - 1 - Math.floor(y / cs);
      return x >= 0 && y >= 0 && ip >= 0 && ip < np && ia >= 0 && ia < na ? ip * na + ia : null;
    }
    function describe(row) {
      const ip = Math.floor(row / na), ia = row % na;
      return "θp0 = " + P.thp[ip].toFixed(1) + "°, θa0 = " + P.tha[ia].toFixed(1) + "°, θ̇p0 = " + degs(P.rates[0]) + "°/s, θ̇a0 = " + degs(P.rates[1]) + "°/s\n" + outcome(P, row) +
        (rows.has(row) ? "" : "\n(run not embedded)");
    }
    canvas.addEventListener("mousemove", (ev) => {
      const row = cellAt(ev);
      if (row === null) { tooltip.style.display = "none"; return; }
      tooltip.textContent = P.name + "\n" + describe(row);
      tooltip.style.display = "block";
      tooltip.style.left = ev.clientX + 14 + "px"; tooltip.style.top = ev.clientY + 14 + "px";
    });
    canvas.addEventListener("mouseleave", () => { tooltip.style.display = "none"; });
    canvas.addEventListener("click", (ev) => { const row = cellAt(ev); if (row !== null) select(k, row); });
    return { P, np, na, cs, canvas, rows, angles, describe };
  });

  const left = stage;
  const info = AV.el("div", { class: "info", id: "info", text: "Click a cell to play its run." });
  const sceneCanvas = AV.el("canvas", { id: "scene", width: "380", height: "380" });
  left.appendChild(sceneCanvas);
  left.appendChild(info);
  const scene = new AV.Scene(sceneCanvas, d.lp + d.la);
  const current = { panel: null, row: null, j: null };
  const player = new AV.Player(left, frame);

  function anglesOf(k, row, i) {
    const q = panels[k], j = q.rows.get(row), m = q.P.replay.m, o = (j * m + i) * 2;
    return [q.angles[o], q.angles[o + 1]];
  }
  function frame(i) {
    if (current.panel === null) {
      scene.draw({ lp: d.lp, la: d.la, thp: 0, tha: 0, t: 0, com: null, trail: null, force: null, label: "upright" });
      return;
    }
    const k = current.panel, row = current.row, trail = [];
    const back = Math.max(0, i - Math.round(1 / panels[k].P.replay.frame_dt));
    for (let s = back; s <= i; s++) {
      const [a, b] = anglesOf(k, row, s);
      if (Number.isFinite(a)) { const L = AV.links(d.lp, d.la, a, b); trail.push([L[2], L[3]]); }
    }
    const [thp, tha] = anglesOf(k, row, i);
    scene.draw({ lp: d.lp, la: d.la, thp, tha, t: player.times[i], com: null, trail, force: null, label: panels[k].P.name });
  }
  function select(k, row) {
    const q = panels[k];
    if (!q.rows.has(row)) {
      info.textContent = q.P.name + ": " + q.describe(row);
      return false;
    }
    current.panel = k; current.row = row;
    info.textContent = q.P.name + ": " + q.describe(row) + "  (tip path of the last second in red)";
    const m = q.P.replay.m, dt = q.P.replay.frame_dt;
    player.load(Array.from({ length: m }, (_, s) => s * dt));
    player.play();
    return true;
  }
  player.load([0]);
  window.acrobotView = {
    player, scene, data: d,
    cellCentre: (k, row) => {
      const q = panels[k], r = q.canvas.getBoundingClientRect();
      const ip = Math.floor(row / q.na), ia = row % q.na;
      const sx = r.width / q.canvas.width, sy = r.height / q.canvas.height;
      return { x: r.left + (ML + (ip + 0.5) * q.cs) * sx, y: r.top + (MT + (q.na - 1 - ia + 0.5) * q.cs) * sy };
    },
    angles: anglesOf,
    state: () => ({ panel: current.panel, row: current.row, frame: player.frame, t: player.times[player.frame],
                    playing: player.playing, drawn: scene.last, info: info.textContent }),
  };
})();
