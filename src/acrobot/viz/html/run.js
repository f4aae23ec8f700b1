// The run page: the Acrobot animated beside its time histories, with a linked cursor.
(function () {
  const d = AV.data();
  const root = document.getElementById("app");
  AV.header(root, d);
  const n = d.t.length;
  const com = d.ths.map((ths, i) => {  // the CoM from the equivalent pendulum (θs, rs), eq. (10)
    const a = ths * Math.PI / 180;
    return [-d.rs[i] * Math.sin(a), d.rs[i] * Math.cos(a)];
  });
  const left = AV.el("div", { class: "left" });
  const right = AV.el("div", { class: "right" });
  root.appendChild(AV.el("div", { class: "row" }, [left, right]));
  const canvas = AV.el("canvas", { id: "scene", width: "440", height: "440" });
  left.appendChild(canvas);
  left.appendChild(AV.el("div", { class: "legend", text: "links (blue), CoM × and the equivalent pendulum (red, dashed), push (orange)" }));
  const scene = new AV.Scene(canvas, d.lp + d.la);
  const shade = d.push ? [d.push.t0, d.push.t1] : null;
  const deg = (v) => (v === null ? null : v * 180 / Math.PI);
  const specs = [
    { id: "plot-ths", series: [{ y: d.ths, colour: "#1f77b4", label: "θs [deg]" }], hline: 0 },
    { id: "plot-rs", series: [{ y: d.rs, colour: "#2ca02c", label: "rs [m]" }], hline: d.r_upright },
    { id: "plot-tau", series: [{ y: d.tau, colour: "#9467bd", label: "τa [N m]" }], hline: 0 },
    { id: "plot-q", series: [{ y: d.thp.map(deg), colour: "#1f77b4", label: "θp [deg]" },
                             { y: d.tha.map(deg), colour: "#ff7f0e", label: "θa [deg]" }], hline: 0 },
  ];
  const player = new AV.Player(left, frame);
  const plots = specs.map((s) => {
    const c = AV.el("canvas", { id: s.id, width: "560", height: "130" });
    right.appendChild(c);
    return new AV.Plot(c, { t: d.t, series: s.series, hline: s.hline, shade }, (t) => player.seekTime(t));
  });
  const trailN = Math.max(1, Math.round(1.0 / Math.max(d.t[1] - d.t[0], 1e-9)));
  function frame(i) {
    const t = d.t[i];
    const on = d.push && t >= d.push.t0 && t < d.push.t1;
    scene.draw({ lp: d.lp, la: d.la, thp: d.thp[i], tha: d.tha[i], t, com: com[i],
                 trail: com.slice(Math.max(0, i - trailN), i + 1),
                 force: on ? [d.push.fx, d.push.fy] : null, label: null });
    for (const p of plots) p.cursor(t);
  }
  player.load(d.t);
  window.acrobotView = {
    player, scene, plots, data: d,
    state: () => ({ frame: player.frame, t: d.t[player.frame], index: d.index[player.frame],
                    playing: player.playing, drawn: scene.last, cursorX: plots.map((p) => p.cursorX) }),
  };
})();
