// The station page's figures, the cell in 3D and the operator's input
// (stereotrack.remote.page): polls /figures.json every 100 ms (the figures, the alert, the
// overlays: handed to station_picture.js), posts the gamepad's or keyboard's input to /input
// at 25 Hz, draws the robots as lines through their link origins (drag to turn the view).
// The run's token (window.TOKEN, from the page's address) goes with every request.
"use strict";
// the run's token (in this page's address, as the station printed it): sent back on every
// request, so that no other site open in this browser can use the station (page_guard.py)
const AUTH = {"X-Stereotrack-Token": window.TOKEN};
const MAX_SPEED = 0.5, DEADZONE = 0.15, POST_MS = 40;
const keys = new Set();
let lastInput = {v_world_m_s: [0, 0, 0], enabled: false, source: "none"};
let figures = null, yaw = -0.6, pitch = 0.35, drag = null;

window.addEventListener("keydown", (e) => { keys.add(e.key.toLowerCase()); });
window.addEventListener("keyup", (e) => { keys.delete(e.key.toLowerCase()); });
window.addEventListener("blur", () => keys.clear());

function deadzone(a) {
  const m = Math.max(Math.abs(a) - DEADZONE, 0) / (1 - DEADZONE);
  return Math.sign(a) * Math.min(m, 1);
}

function toVelocity(s) {  // (forward, left, up) in [-1, 1] -> m/s, norm limited
  const n = Math.hypot(s[0], s[1], s[2]);
  const k = MAX_SPEED / Math.max(1, n);
  return s.map((x) => x * k);
}

function readInput() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  for (const p of pads) {
    if (!p || !p.connected || p.axes.length < 4) continue;
    const s = [-deadzone(p.axes[1]), -deadzone(p.axes[0]), -deadzone(p.axes[3])];
    const held = p.buttons.length > 5 && p.buttons[5].pressed;
    return {v_world_m_s: toVelocity(s), enabled: held, source: "gamepad " + p.id};
  }
  const k = (a, b) => (keys.has(a) ? 1 : 0) - (keys.has(b) ? 1 : 0);
  const s = [k("w", "s"), k("a", "d"), k("r", "f")];
  return {v_world_m_s: toVelocity(s), enabled: keys.has(" "), source: "keyboard"};
}

async function postInput() {
  lastInput = readInput();
  try {
    await fetch("/input", {method: "POST",
      headers: {...AUTH, "Content-Type": "application/json"},
      body: JSON.stringify({v_world_m_s: lastInput.v_world_m_s, enabled: lastInput.enabled})});
  } catch (e) { /* the station is gone: the cell's dead-man stops the leader */ }
}

function fmt(x, digits, unit) {
  return (x === null || x === undefined) ? "-" : x.toFixed(digits) + (unit || "");
}

function counts(d) {
  if (!d) return "-";
  return Object.entries(d).map(([k, v]) => k.replace(/_/g, " ") + " " + v).join(", ");
}

function show(f) {
  const alert = document.getElementById("alert");
  alert.textContent = f.alert || "";
  alert.className = f.alert ? "on" : "";
  const mode = document.getElementById("mode");
  mode.textContent = f.mode || "-";
  mode.className = f.mode || "";
  document.getElementById("stop_reason").textContent = f.stop_reason || "-";
  const c = f.command;
  document.getElementById("input").textContent = lastInput.source + ": " +
    c.v_world_m_s.map((x) => x.toFixed(2)).join(" ") + " m/s" + (c.enabled ? ", enabled" : ", released");
  document.getElementById("delay").textContent = fmt(f.one_way_delay_ms, 0, " ms");
  document.getElementById("latency").textContent = fmt(f.command_latency_ms, 0, " ms");
  document.getElementById("sp_loss").textContent = fmt(f.setpoint_loss === null ? null : 100 * f.setpoint_loss, 1, " %");
  document.getElementById("image").textContent = fmt(f.image_fps, 1, " fps") + ", age " +
    fmt(f.image_age_ms, 0, " ms") + ", loss " + fmt(100 * f.image_loss, 0, " %") +
    (f.image_size ? ", " + f.image_size.join("x") : "");
  document.getElementById("pointing").textContent = fmt(f.pointing_error_deg, 3, " deg");
  document.getElementById("clamps").textContent = (f.clamps ?? "-") + " / " + (f.stops ?? "-");
  document.getElementById("faults").textContent = f.faults.length ? f.faults.join("; ") : "none";
  document.getElementById("dropped_cell").textContent = counts(f.dropped_at_cell);
  document.getElementById("dropped_station").textContent = counts(f.dropped_at_station);
  document.getElementById("offset").textContent = fmt(f.clock_offset_s, 3, " s");
  const v = window.stationPicture.state.stats;
  document.getElementById("video_figures").textContent = v && v.available !== false
    ? fmt(v.fps, 1, " fps") + ", latency " + fmt(v.latency_ms, 0, " ms") +
      (v.size_px ? ", " + v.size_px.join("x") : "") + (v.eyes === 2 ? ", stereo" : ", mono")
    : "none: the picture is the cell's JPEG";
  drawScene(f.scene);
}

function project(p, w, h) {  // world (z up) -> canvas: turn by yaw about z, tilt by pitch
  const cx = 2.0, cy = 0.0, cz = 1.0, s = 95;
  const x = p[0] - cx, y = p[1] - cy, z = p[2] - cz;
  const xr = Math.cos(yaw) * x - Math.sin(yaw) * y, yr = Math.sin(yaw) * x + Math.cos(yaw) * y;
  const up = z * Math.cos(pitch) - yr * Math.sin(pitch);
  return [w / 2 + s * xr, h / 2 - s * up];
}

function polyline(ctx, pts, colour, width) {
  ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.beginPath();
  pts.forEach((p, i) => (i ? ctx.lineTo(p[0], p[1]) : ctx.moveTo(p[0], p[1])));
  ctx.stroke();
  ctx.fillStyle = colour;
  for (const p of pts) { ctx.beginPath(); ctx.arc(p[0], p[1], width, 0, 2 * Math.PI); ctx.fill(); }
}

function drawScene(scene) {
  const cv = document.getElementById("scene"), ctx = cv.getContext("2d");
  const w = cv.width, h = cv.height;
  ctx.clearRect(0, 0, w, h);
  ctx.strokeStyle = "#ccc"; ctx.lineWidth = 1;
  for (let i = -2; i <= 6; i++) {  // the floor grid, 1 m
    let a = project([i, -3, 0], w, h), b = project([i, 3, 0], w, h);
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
  }
  for (let j = -3; j <= 3; j++) {
    let a = project([-2, j, 0], w, h), b = project([6, j, 0], w, h);
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
  }
  if (!scene) return;
  polyline(ctx, scene.follower.map((p) => project(p, w, h)), "#f07820", 6);
  polyline(ctx, scene.leader.map((p) => project(p, w, h)), "#d06010", 6);
  if (scene.target) {
    const cam = project(scene.follower[scene.follower.length - 1], w, h);
    const t = project(scene.target, w, h);
    ctx.strokeStyle = "#1a1"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(cam[0], cam[1]); ctx.lineTo(t[0], t[1]); ctx.stroke();
    ctx.fillStyle = "#e01010"; ctx.beginPath(); ctx.arc(t[0], t[1], 7, 0, 2 * Math.PI); ctx.fill();
  }
}

const sceneCanvas = document.getElementById("scene");
sceneCanvas.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY, yaw, pitch]; });
window.addEventListener("mouseup", () => { drag = null; });
window.addEventListener("mousemove", (e) => {
  if (!drag) return;
  yaw = drag[2] + (e.clientX - drag[0]) * 0.01;
  pitch = Math.max(-1.4, Math.min(1.4, drag[3] + (e.clientY - drag[1]) * 0.01));
  if (figures) drawScene(figures.scene);
});

async function poll() {
  try {
    const r = await fetch("/figures.json", {headers: AUTH});
    if (!r.ok) throw new Error("HTTP " + r.status);
    figures = await r.json();
    show(figures);
    window.stationPicture.update(figures, true);
  } catch (e) {
    const alert = document.getElementById("alert");
    alert.textContent = "the station process does not answer";
    alert.className = "on";
    window.stationPicture.update(null, false);
  }
}

setInterval(postInput, POST_MS);
setInterval(poll, 100);
