// goniocal live: polls /api/spot and the images; sets exposure and gain with a POST that carries
// the token header (docs/web.md).
"use strict";
const token = document.querySelector('meta[name="goniocal-token"]').content;
const query = new URLSearchParams(location.search).get("token");
const suffix = query ? "token=" + encodeURIComponent(query) + "&" : "";
const headers = query ? { "X-Goniocal-Token": query } : {};
const text = (id, value) => { document.getElementById(id).textContent = value; };
const fixed = (x, digits) => (x === null || x === undefined ? "-" : Number(x).toFixed(digits));
let chart = null;
if (window.Chart) {
  chart = new Chart(document.getElementById("trend"), {
    type: "line",
    data: { labels: [], datasets: [
      { label: "u - mean (px)", data: [], borderColor: "#c33", pointRadius: 0, yAxisID: "px" },
      { label: "v - mean (px)", data: [], borderColor: "#33c", pointRadius: 0, yAxisID: "px" },
      { label: "peak (DN)", data: [], borderColor: "#3a3", pointRadius: 0, yAxisID: "dn" }] },
    options: { animation: false, responsive: false,
               scales: { px: { position: "left" }, dn: { position: "right" } } },
  });
}

function showTrend(trend) {
  if (!chart) return;
  const mean = (key) => {
    const xs = trend.map((p) => p[key]).filter((x) => x !== null);
    return xs.length ? xs.reduce((a, b) => a + b, 0) / xs.length : 0;
  };
  const mu = mean("u"), mv = mean("v");
  chart.data.labels = trend.map((p) => p.frame_id);
  chart.data.datasets[0].data = trend.map((p) => (p.u === null ? null : p.u - mu));
  chart.data.datasets[1].data = trend.map((p) => (p.v === null ? null : p.v - mv));
  chart.data.datasets[2].data = trend.map((p) => p.peak);
  chart.update();
}

let lastFrame = -1;
async function poll() {
  try {
    const response = await fetch("/api/spot?" + suffix, { headers });
    const j = await response.json();
    if (!response.ok) throw new Error(j.error || response.status);
    text("status", j.camera_error ? "camera stopped: " + j.camera_error : "live");
    text("rate", fixed(j.frames_per_s, 1));
    if (j.exposure_us !== null && document.activeElement.id !== "exposure") document.getElementById("exposure").value = j.exposure_us;
    if (j.gain_db !== null && document.activeElement.id !== "gain") document.getElementById("gain").value = j.gain_db;
    if (j.frame && j.frame.id !== lastFrame) {
      lastFrame = j.frame.id;
      const s = j.spot;
      text("u", fixed(s.u, 3));
      text("v", fixed(s.v, 3));
      text("peak", fixed(s.peak, 1));
      text("fraction", (100 * s.fraction_of_full_scale).toFixed(1) + " %" + (s.saturated ? " SATURATED" : ""));
      document.getElementById("fraction").className = s.saturated ? "saturated" : "";
      text("snr", fixed(s.snr, 1));
      text("spot-size", fixed(s.size, 2));
      text("flags", s.flags.length ? s.flags.join(" ") : "none");
      document.getElementById("flags").className = s.flags.length ? "flagged" : "";
      text("frame-id", j.frame.id);
      text("size", j.frame.width + "x" + j.frame.height + ", " + j.frame.bits + " bits");
      const stamp = "t=" + j.frame.id + "&";
      document.getElementById("frame").src = "/api/frame.png?" + suffix + stamp;
      document.getElementById("zoom").src = "/api/zoom.png?" + suffix + stamp;
      showTrend(j.trend);
    }
  } catch (e) {
    text("status", "no answer: " + e.message);
  }
  setTimeout(poll, 100);
}

document.getElementById("camera").addEventListener("submit", async (event) => {
  event.preventDefault();
  const body = {};
  const exposure = document.getElementById("exposure").value, gain = document.getElementById("gain").value;
  if (exposure !== "") body.exposure_us = Number(exposure);
  if (gain !== "") body.gain_db = Number(gain);
  const response = await fetch("/api/camera?" + suffix, {
    method: "POST", body: JSON.stringify(body),
    headers: Object.assign({ "Content-Type": "application/json", "X-Goniocal-Token": query || token }, headers),
  });
  const j = await response.json();
  text("camera-result", response.ok ? "set" : j.error);
});

poll();
