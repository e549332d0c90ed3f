// goniocal serve / run --serve: polls /api/run and /api/observations (docs/web.md); read-only.
"use strict";
const query = new URLSearchParams(location.search).get("token");
const suffix = query ? "token=" + encodeURIComponent(query) + "&" : "";
const headers = query ? { "X-Goniocal-Token": query } : {};
const text = (id, value) => { document.getElementById(id).textContent = value; };
const fixed = (x, digits) => (x === null || x === undefined ? "-" : Number(x).toFixed(digits));
const duration = (s) => {
  if (s === null || s === undefined) return "-";
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = Math.round(s % 60);
  return (h ? h + " h " : "") + (h || m ? m + " min " : "") + sec + " s";
};
let chart = null;
let shownFigures = "";

async function get(path) {
  const response = await fetch(path + (path.includes("?") ? "&" : "?") + suffix, { headers });
  const j = await response.json();
  if (!response.ok) throw new Error(j.error || response.status);
  return j;
}

function showRun(j) {
  text("state", j.state);
  text("directory", j.directory);
  text("done", j.done);
  text("total", j.total === null ? "?" : j.total);
  text("pass", j.pass === null ? "-" : j.pass);
  text("rate", fixed(j.rate_positions_per_s, 2));
  text("eta", j.state === "running" ? duration(j.eta_s) : "-");
  const progress = document.getElementById("progress");
  progress.value = j.fraction === null ? 0 : j.fraction;
  text("problem", [j.journal_error, j.plan_error, j.result_error].filter((x) => x).join("; "));
  const l = j.last || {};
  text("last-index", l.index === undefined ? "-" : l.index);
  text("last-kind", l.kind || "-");
  text("last-psi", fixed(l.psi_deg, 4));
  text("last-phi", fixed(l.phi_deg, 4));
  text("last-u", fixed(l.u, 3));
  text("last-v", fixed(l.v, 3));
  text("last-peak", fixed(l.peak, 1));
  text("last-snr", fixed(l.snr, 1));
  text("faults", j.faults);
  document.getElementById("faults").className = j.faults ? "fault" : "";
  const d = j.drift.length ? j.drift[j.drift.length - 1] : null;
  text("drift", d ? fixed(d.du, 3) + ", " + fixed(d.dv, 3) : "-");
  const r = j.result;
  text("result", r ? (r.rms_px ? "RMS u " + fixed(r.rms_px.u, 4) + " px, v " + fixed(r.rms_px.v, 4) + " px" : "solved")
                     + (r.status ? " (" + r.status + ")" : "") : "not solved yet");
  const notes = document.getElementById("notes");
  notes.replaceChildren(...j.notes.slice().reverse().map((n) => {
    const li = document.createElement("li");
    li.textContent = n.kind + ": " + n.message;
    if (n.kind === "fault") li.className = "fault";
    return li;
  }));
  const figures = j.figures.join(",");
  if (figures !== shownFigures) {
    shownFigures = figures;
    document.getElementById("figures").replaceChildren(...j.figures.map((f) => {
      const img = document.createElement("img");
      img.src = "/files/" + f + "?" + suffix;
      img.alt = f;
      return img;
    }));
  }
  if (j.plan && window.Chart && !chart) {
    chart = new Chart(document.getElementById("spots"), {
      type: "scatter",
      data: { datasets: [
        { label: "grid", data: [], pointRadius: 2, backgroundColor: "#36c" },
        { label: "zero revisits", data: [], pointRadius: 3, backgroundColor: "#c33" }] },
      options: { animation: false, responsive: false,
                 scales: { x: { min: 0, max: j.plan.image_width, title: { display: true, text: "u (px)" } },
                           y: { min: 0, max: j.plan.image_height, reverse: true, title: { display: true, text: "v (px)" } } } },
    });
  }
}

async function showSpots() {
  if (!chart) return;
  const j = await get("/api/observations");
  const at = (kind) => j.points.filter((p) => p[2] === kind).map((p) => ({ x: p[3], y: p[4] }));
  chart.data.datasets[0].data = at("grid");
  chart.data.datasets[1].data = at("zero_revisit");
  chart.update();
}

async function poll() {
  try {
    showRun(await get("/api/run"));
    await showSpots();
  } catch (e) {
    text("state", "no answer: " + e.message);
  }
  setTimeout(poll, 1000);
}
poll();
