// The station page's live picture (stereotrack.remote.page): the follower camera's video drawn
// to a canvas frame by frame in the chosen display mode, the overlays on a canvas above it, and
// the STALE mark when news stops.
//
// Source: the WebRTC video (window.stereotrackVideo from /station_video.js, playing into the
// <video>; when its stream has two eyes, the frame holds them side by side, the left eye in
// the left half), else the cell's JPEG (/image.jpg, one eye). Each presented frame
// (requestVideoFrameCallback where the browser has it, else one check per animation frame)
// is drawn at once.
//
// Display modes (keys 1-4 or the buttons; the choice kept in localStorage):
//   sbs        both eyes side by side (a 3D screen, a headset in SBS mode)
//   anaglyph   red-cyan: red from the left eye, green and blue from the right, composed on a
//              2D canvas (multiply by red / by cyan, then add: no per-pixel script)
//   left       the left eye alone;   right   the right eye alone
// A mono stream shows its one picture in every mode (the page says so).
//
// Overlays (from /figures.json's "overlay": each eye's target pixel and view centre, in the
// eye's own pixels, scaled here to the panel shown): a crosshair at each eye's view centre, a
// ring at the target (in anaglyph: the left eye's in red, the right's in cyan; a target off
// the picture: a triangle at its edge), and the line above the picture: video fps and
// latency (onStats), pointing error.
//
// Stale: the cell's status older than stale_after_s (or the station not answering), or no new
// picture for max(stale_after_s, 3 frame intervals), or the video's own stats saying so:
// everything marked at once, the picture dimmed under a STALE banner that says why, the
// figures greyed with the cell's news age; all cleared as soon as news returns.
"use strict";

const MODES = ["sbs", "anaglyph", "left", "right"];
const MODE_KEY = "stereotrack.station.display_mode";

window.stationPicture = (() => {
  const video = document.getElementById("video");
  const jpeg = document.getElementById("camera");
  const picture = document.getElementById("picture");
  const marks = document.getElementById("marks");
  const stage = document.getElementById("stage");
  const ctx = picture.getContext("2d");
  const eyeCanvas = document.createElement("canvas");
  const eyeCtx = eyeCanvas.getContext("2d");
  const s = {
    mode: MODES.includes(localStorage.getItem(MODE_KEY)) ? localStorage.getItem(MODE_KEY) : "sbs",
    source: null, eyes: 1, presented: 0, drawn: 0, lastFrameMs: null, stats: null,
    stale: true, reasons: [], figures: null, figuresMs: null, pollOkMs: null,
    lastDrawMs: [],
  };

  function frameSource() {  // [element, width, height] or null
    if (s.source === "video" && video.videoWidth > 0) {
      return [video, video.videoWidth, video.videoHeight];
    }
    if (s.source === "jpeg" && jpeg.naturalWidth > 0) {
      return [jpeg, jpeg.naturalWidth, jpeg.naturalHeight];
    }
    return null;
  }

  function panels(w, h) {  // what is drawn: canvas size and, per panel, the eye and its box
    const eyes = s.eyes === 2 ? 2 : 1, ew = eyes === 2 ? Math.floor(w / 2) : w;
    if (eyes === 1) return {w: w, h: h, list: [{eye: 0, x: 0, sx: 0, colour: null}]};
    if (s.mode === "sbs") {
      return {w: 2 * ew, h: h, list: [{eye: 0, x: 0, sx: 0, colour: null},
                                      {eye: 1, x: ew, sx: ew, colour: null}]};
    }
    if (s.mode === "anaglyph") {
      return {w: ew, h: h, anaglyph: true, list: [{eye: 0, x: 0, sx: 0, colour: "#ff2020"},
                                                  {eye: 1, x: 0, sx: ew, colour: "#00ffff"}]};
    }
    const eye = s.mode === "left" ? 0 : 1;
    return {w: ew, h: h, list: [{eye: eye, x: 0, sx: eye * ew, colour: null}]};
  }

  function draw() {
    const src = frameSource();
    if (!src) return;
    const t0 = performance.now();
    const [el, w, h] = src, p = panels(w, h);
    if (picture.width !== p.w || picture.height !== p.h) {
      picture.width = p.w; picture.height = p.h; layout();
    }
    const ew = p.list.length === 2 && !p.anaglyph ? p.w / 2 : p.w;
    if (p.anaglyph) {
      ctx.globalCompositeOperation = "copy";
      ctx.drawImage(el, 0, 0, ew, h, 0, 0, ew, h);
      ctx.globalCompositeOperation = "multiply";
      ctx.fillStyle = "#ff0000"; ctx.fillRect(0, 0, ew, h);
      if (eyeCanvas.width !== ew || eyeCanvas.height !== h) {
        eyeCanvas.width = ew; eyeCanvas.height = h;
      }
      eyeCtx.globalCompositeOperation = "copy";
      eyeCtx.drawImage(el, ew, 0, ew, h, 0, 0, ew, h);
      eyeCtx.globalCompositeOperation = "multiply";
      eyeCtx.fillStyle = "#00ffff"; eyeCtx.fillRect(0, 0, ew, h);
      ctx.globalCompositeOperation = "lighter";
      ctx.drawImage(eyeCanvas, 0, 0);
      ctx.globalCompositeOperation = "source-over";
    } else {
      for (const q of p.list) ctx.drawImage(el, q.sx, 0, ew, h, q.x, 0, ew, h);
    }
    s.drawn += 1;
    s.lastDrawMs.push(performance.now() - t0);
    if (s.lastDrawMs.length > 60) s.lastDrawMs.shift();
    drawMarks();
  }

  function presented() {
    s.presented += 1;
    s.lastFrameMs = performance.now();
    draw();
    if (s.stale) refresh();
  }

  function layout() {  // the picture as large as the window allows, its aspect kept
    const box = stage.parentElement.getBoundingClientRect();
    const availW = box.width;
    const availH = window.innerHeight - stage.getBoundingClientRect().top - 12;
    const k = Math.max(0.1, Math.min(availW / picture.width, availH / picture.height));
    const cw = Math.floor(picture.width * k), ch = Math.floor(picture.height * k);
    for (const c of [picture, marks]) { c.style.width = cw + "px"; c.style.height = ch + "px"; }
    stage.style.width = cw + "px"; stage.style.height = ch + "px";
    marks.width = cw; marks.height = ch;
    drawMarks();
  }

  function ring(g, x, y, r, colour) {
    g.strokeStyle = colour; g.lineWidth = 3;
    g.beginPath(); g.arc(x, y, r, 0, 2 * Math.PI); g.stroke();
  }

  function drawMarks() {
    const g = marks.getContext("2d");
    g.clearRect(0, 0, marks.width, marks.height);
    const eyes = (s.figures && s.figures.overlay && s.figures.overlay.eyes) || [];
    const src = frameSource();
    if (!eyes.length || !src) return;
    const p = panels(src[1], src[2]);
    const k = marks.width / picture.width;  // display px per picture px
    const pw = (p.list.length === 2 && !p.anaglyph ? p.w / 2 : p.w) * k, ph = p.h * k;
    for (const q of p.list) {
      const e = eyes[Math.min(q.eye, eyes.length - 1)];
      const sx = pw / e.width_px, sy = ph / e.height_px, x0 = q.x * k;
      const [cx, cy] = [x0 + sx * (e.centre_px[0] + 0.5), sy * (e.centre_px[1] + 0.5)];
      g.strokeStyle = q.colour ? "#ffffff" : "#40ff40"; g.lineWidth = 1.5;
      g.beginPath();
      g.moveTo(cx - 18, cy); g.lineTo(cx - 5, cy); g.moveTo(cx + 5, cy); g.lineTo(cx + 18, cy);
      g.moveTo(cx, cy - 18); g.lineTo(cx, cy - 5); g.moveTo(cx, cy + 5); g.lineTo(cx, cy + 18);
      g.stroke();
      if (!e.target_px) continue;
      const tx = x0 + sx * (e.target_px[0] + 0.5), ty = sy * (e.target_px[1] + 0.5);
      const colour = q.colour || "#ff3030";
      if (e.inside) { ring(g, tx, ty, 11, colour); continue; }
      const ex = Math.min(Math.max(tx, x0 + 10), x0 + pw - 10);  // off the picture: its edge
      const ey = Math.min(Math.max(ty, 10), ph - 10), a = Math.atan2(ty - ey, tx - ex);
      g.fillStyle = colour; g.beginPath();
      g.moveTo(ex + 10 * Math.cos(a), ey + 10 * Math.sin(a));
      g.lineTo(ex + 10 * Math.cos(a + 2.4), ey + 10 * Math.sin(a + 2.4));
      g.lineTo(ex + 10 * Math.cos(a - 2.4), ey + 10 * Math.sin(a - 2.4));
      g.fill();
    }
  }

  function setMode(mode) {
    if (!MODES.includes(mode)) return;
    s.mode = mode;
    localStorage.setItem(MODE_KEY, mode);
    for (const b of document.querySelectorAll("#modes button")) {
      b.classList.toggle("on", b.dataset.mode === mode);
    }
    stage.dataset.mode = mode;
    draw(); layout();
  }

  function fmt(x, digits, unit) {
    return (x === null || x === undefined) ? "-" : x.toFixed(digits) + unit;
  }

  function newsAge(now) {  // the age of the cell's newest status, as the page knows it
    const f = s.figures;
    if (!f || f.status_age_ms === null || s.figuresMs === null) return "-";
    return ((f.status_age_ms + now - s.figuresMs) / 1e3).toFixed(1) + " s";
  }

  function refresh() {  // the stale marks and the line above the picture, from what is known
    const now = performance.now(), f = s.figures, news = [], pic = [];
    const after = (f && f.stale_after_s) || 1.0;
    const fps = (s.stats && s.stats.fps) || (f && f.image_fps) || 0;
    if (s.pollOkMs === null || now - s.pollOkMs > 1e3 * after) {
      news.push("the station process does not answer");
    } else if (f.status_age_ms === null) {
      news.push("no news from the cell yet");
    } else {
      const age = (f.status_age_ms + now - s.figuresMs) / 1e3;
      if (age > after) news.push("no news from the cell for " + age.toFixed(1) + " s");
    }
    if (s.lastFrameMs === null) {
      pic.push("no picture yet");
    } else {
      const age = (now - s.lastFrameMs) / 1e3;
      if (age > Math.max(after, fps > 0 ? 3 / fps : 0)) {
        pic.push("no new picture for " + age.toFixed(1) + " s");
      } else if (s.stats && s.stats.stale) {
        pic.push("the video says its picture is stale");
      }
    }
    s.reasons = news.concat(pic);
    s.stale = s.reasons.length > 0;
    stage.classList.toggle("stale", s.stale);
    stage.dataset.stale = s.stale ? "1" : "0";
    document.getElementById("stale_why").textContent = s.reasons.join("; ");
    for (const id of ["figures", "hud", "scene"]) {  // all at once
      document.getElementById(id).classList.toggle("stale", s.stale);
    }
    document.getElementById("news_age").textContent = newsAge(now);
    const v = s.stats, mono = s.eyes !== 2;
    document.getElementById("mono").style.display = mono ? "inline" : "none";
    document.getElementById("hud").textContent = (s.source === "video" && v
      ? "video " + fmt(v.fps, 1, " fps") + ", latency " + fmt(v.latency_ms, 0, " ms") +
        (v.size_px ? ", " + v.size_px.join("x") : "")
      : "picture: JPEG " + fmt(f && f.image_fps, 1, " fps") +
        (f && f.image_age_ms !== null ? ", age " + fmt(f.image_age_ms, 0, " ms") : "")) +
      (mono ? ", mono" : ", stereo") + " | pointing error " +
      fmt(f && f.pointing_error_deg, 3, " deg");
  }

  function update(figures, pollOk) {  // a poll's answer (pollOk false: the station is gone)
    const now = performance.now();
    if (pollOk) {
      s.figures = figures; s.figuresMs = now; s.pollOkMs = now;
      if (s.source !== "video" && figures.image_seq !== null &&
          figures.image_seq !== s.jpegSeq) {
        s.jpegSeq = figures.image_seq;
        jpeg.src = "/image.jpg?seq=" + figures.image_seq + "&token=" +
          encodeURIComponent(window.TOKEN);
      }
      drawMarks();
    }
    refresh();
  }

  function onFrame() {
    presented();
    video.requestVideoFrameCallback(onFrame);
  }

  function startVideo() {
    const api = window.stereotrackVideo;
    if (!api || typeof api.start !== "function") {
      s.source = "jpeg";
      return;
    }
    s.source = "video";
    api.start(video, {token: window.TOKEN, onStats: (st) => {
      s.stats = st;
      s.source = st && st.available === false ? "jpeg" : "video";  // no video at the cell
      if (st && (st.eyes === 1 || st.eyes === 2) && st.eyes !== s.eyes) { s.eyes = st.eyes; draw(); }
    }});
    if ("requestVideoFrameCallback" in HTMLVideoElement.prototype) {
      video.requestVideoFrameCallback(onFrame);
    } else {
      let last = -1;
      const tick = () => {
        if (video.currentTime !== last) { last = video.currentTime; presented(); }
        requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
    }
  }

  jpeg.addEventListener("load", () => { if (s.source === "jpeg") presented(); });
  for (const b of document.querySelectorAll("#modes button")) {
    b.addEventListener("click", () => setMode(b.dataset.mode));
  }
  window.addEventListener("keydown", (e) => {
    const i = "1234".indexOf(e.key);
    if (i >= 0 && e.key.length === 1) setMode(MODES[i]);
  });
  window.addEventListener("resize", layout);
  setMode(s.mode);
  startVideo();
  setInterval(refresh, 100);
  refresh();
  return {state: s, update: update, setMode: setMode, draw: draw};
})();
