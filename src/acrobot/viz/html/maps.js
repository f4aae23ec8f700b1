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
             sw(d.colours.diverged), "diverged", AV.el("b", { text: "×" }), "helicopter (|Δθa| > 2π)");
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
    if (P.heli[row] === "1") txt += ", helicopter";
    return txt;
  }

  const panels = d.panels.map((P, k) => {
    const np = P.thp.length, na = P.tha.length;
    const cs = Math.max(3, Math.floor(360 / Math.max(np, na)));
    const canvas = AV.el("canvas", { id: "map-" + k, width: String(cs * np), height: String(cs * na) });
    const c = canvas.getContext("2d");
    const rows = P.replay ? new Map(P.replay.rows.map((r, j) => [r, j])) : new Map();
    const angles = P.replay ? decode(P.replay.angles) : null;
    for (let ip = 0; ip < np; ip++) for (let ia = 0; ia < na; ia++) {
      const row = ip * na + ia, s = P.status[row];
      c.fillStyle = s === "1" ? d.palette[Math.min(d.palette.length - 1, Math.floor(P.settle[row] / d.t_final * d.palette.length))]
        : s === "2" ? d.colours.diverged : d.colours.not_converged;
      c.fillRect(ip * cs, (na - 1 - ia) * cs, cs, cs);
      if (P.heli[row] === "1") {
        c.strokeStyle = "#000"; c.lineWidth = 1; c.beginPath();
        const x0 = ip * cs + cs * 0.25, y0 = (na - 1 - ia) * cs + cs * 0.25, w = cs * 0.5;
        c.moveTo(x0, y0); c.lineTo(x0 + w, y0 + w); c.moveTo(x0, y0 + w); c.lineTo(x0 + w, y0); c.stroke();
      }
    }
    const step = (v) => (v.length > 1 ? v[1] - v[0] : 1);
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
    mapsDiv.appendChild(AV.el("div", { class: "panel" }, [
      AV.el("h2", { text: P.name + ": " + P.label + " — converged " + (100 * P.converged_fraction).toFixed(1) + "%" }),
      canvas,
      AV.el("div", { text: "x: initial θp " + range(P.thp) + ", y: initial θa " + range(P.tha) + "; " + sub }),
    ]));
    function cellAt(ev) {
      const r = canvas.getBoundingClientRect();
      const ip = Math.floor((ev.clientX - r.left) / r.width * np);
      const ia = na - 1 - Math.floor((ev.clientY - r.top) / r.height * na);
      return ip >= 0 && ip < np && ia >= 0 && ia < na ? ip * na + ia : null;
    }
    function describe(row) {
      const ip = Math.floor(row / na), ia = row % na;
      return "θp0 = " + P.thp[ip].toFixed(1) + "°, θa0 = " + P.tha[ia].toFixed(1) + "°, θ̇p0 = " + P.rates[0] + ", θ̇a0 = " + P.rates[1] + " rad/s\n" + outcome(P, row) +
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
      return { x: r.left + (ip + 0.5) * r.width / q.np, y: r.top + (q.na - 1 - ia + 0.5) * r.height / q.na };
    },
    angles: anglesOf,
    state: () => ({ panel: current.panel, row: current.row, frame: player.frame, t: player.times[player.frame],
                    playing: player.playing, drawn: scene.last, info: info.textContent }),
  };
})();
