// stereotrack's live video on the station page (served at /station_video.js?token=T).
//
//   const ctl = window.stereotrackVideo.start(videoElement, {token, onStats});
//   onStats({available, fps, latency_ms, latency_p99_ms, size_px, eyes, stale, state, error})
//   ctl.stop();  window.stereotrackVideo.readStamp(videoElement, eyes) -> {seq, t_capture_s}|null
//
// A receive-only WebRTC connection (no STUN/TURN server: iceServers []), its offer relayed to
// the cell by the station (POST /video/offer) over the authenticated link; the picture plays in
// the element (all eyes side by side, left first). Each presented frame's RTP timestamp
// (requestVideoFrameCallback) goes back to the station four times a second (POST
// /video/presented) with how long ago it was presented; the station forwards them to the cell,
// which knows each frame's capture time from its RTP timestamp: the glass-to-glass latency
// comes back in the answer (the cell's figures, p50/p99 over 5 s). A failed or closed
// connection is made anew after 2 s. Until the cell reports a video (/figures.json's "video",
// polled once a second) no offer is made and onStats says {available: false} (the page shows
// the cell's JPEG meanwhile); then {available: true, ...}.
(function () {
  "use strict";

  const STAMP = { grid: 40, perRow: 26, bits: 104 };

  async function post(path, token, body) {
    const r = await fetch(path, {
      method: "POST", cache: "no-store",
      headers: { "Content-Type": "application/json", "X-Stereotrack-Token": token },
      body: JSON.stringify(body),
    });
    if (!r.ok) throw new Error(`${path}: ${r.status} ${await r.text()}`);
    return r.json();
  }

  function gathered(pc, timeoutMs) {
    if (pc.iceGatheringState === "complete") return Promise.resolve();
    return new Promise((resolve) => {
      const done = () => { pc.removeEventListener("icegatheringstatechange", check); resolve(); };
      const check = () => { if (pc.iceGatheringState === "complete") done(); };
      pc.addEventListener("icegatheringstatechange", check);
      setTimeout(done, timeoutMs);
    });
  }

  // The pixel stamp (stereotrack.video.pixel_stamp) of the left eye, read from the element.
  function readStamp(video, eyes) {
    const vw = video.videoWidth, vh = video.videoHeight;
    if (!vw || !vh) return null;
    const size = vw / (eyes || 2) / STAMP.grid;
    const h = Math.min(vh, Math.ceil(4 * size) + 2);
    const c = readStamp.canvas || (readStamp.canvas = document.createElement("canvas"));
    c.width = vw; c.height = h;
    const ctx = c.getContext("2d", { willReadFrequently: true });
    ctx.drawImage(video, 0, 0, vw, h, 0, 0, vw, h);
    const px = ctx.getImageData(0, 0, vw, h).data;
    const bytes = new Array(13).fill(0);
    for (let k = 0; k < STAMP.bits; k++) {
      const y = Math.floor(k / STAMP.perRow) * size, x = (k % STAMP.perRow) * size;
      const r0 = Math.round(y + size / 4), r1 = Math.round(y + 3 * size / 4);
      const c0 = Math.round(x + size / 4), c1 = Math.round(x + 3 * size / 4);
      let sum = 0, n = 0;
      for (let r = r0; r < r1; r++) {
        for (let col = c0; col < c1; col++) {
          const i = 4 * (r * vw + col);
          sum += (px[i] + px[i + 1] + px[i + 2]) / 3; n++;
        }
      }
      if (n && sum / n > 127.5) bytes[k >> 3] |= 0x80 >> (k & 7);
    }
    let check = 0xA5;
    for (let i = 0; i < 12; i++) check += bytes[i];
    if ((check & 0xFF) !== bytes[12]) return null;
    let seq = 0, tUs = 0;
    for (let i = 0; i < 4; i++) seq = seq * 256 + bytes[i];
    for (let i = 4; i < 12; i++) tUs = tUs * 256 + bytes[i];
    return { seq, t_capture_s: tUs * 1e-6 };
  }

  function start(video, opts) {
    const token = opts.token;
    const onStats = opts.onStats || (() => {});
    const state = { pc: null, vid: null, stopped: false, pending: [], shown: [], fig: null,
                    error: null, lastFrame: 0, available: false };

    function onFrame(now, meta) {
      if (state.stopped) return;
      const t = meta.presentationTime !== undefined ? meta.presentationTime : now;
      if (meta.rtpTimestamp !== undefined) state.pending.push([meta.rtpTimestamp, t]);
      state.shown.push(now);
      state.lastFrame = performance.now();
      video.requestVideoFrameCallback(onFrame);
    }

    async function cellHasVideo() {
      try {
        const r = await fetch("/figures.json", { cache: "no-store",
                                                 headers: { "X-Stereotrack-Token": token } });
        return r.ok && !!(await r.json()).video;
      } catch (e) {
        return false;
      }
    }

    async function connect() {
      if (state.stopped) return;
      if (!state.available) {
        state.available = await cellHasVideo();
        if (!state.available) { setTimeout(connect, 1000); return; }
      }
      const pc = new RTCPeerConnection({ iceServers: [] });
      state.pc = pc;
      pc.addTransceiver("video", { direction: "recvonly" });
      pc.ontrack = (ev) => {
        video.srcObject = ev.streams && ev.streams[0] ? ev.streams[0] : new MediaStream([ev.track]);
        video.muted = true;
        video.play().catch(() => {});
      };
      pc.onconnectionstatechange = () => {
        if (["failed", "closed"].includes(pc.connectionState) && state.pc === pc) retry();
      };
      try {
        await pc.setLocalDescription(await pc.createOffer());
        await gathered(pc, 3000);
        const ans = await post("/video/offer", token,
                               { sdp: pc.localDescription.sdp, type: "offer" });
        state.vid = ans.vid;
        await pc.setRemoteDescription({ type: ans.type, sdp: ans.sdp });
        state.error = null;
      } catch (e) {
        state.error = String(e);
        retry();
      }
    }

    function retry() {
      if (state.stopped) return;
      if (state.pc) { try { state.pc.close(); } catch (e) { /* closed already */ } }
      state.pc = null;
      setTimeout(connect, 2000);
    }

    async function report() {
      if (state.stopped) return;
      const now = performance.now();
      if (!state.available) {
        onStats({ available: false, fps: 0, latency_ms: null, latency_p99_ms: null,
                  size_px: null, eyes: null, stale: false, state: "no video at the cell",
                  error: null });
        return;
      }
      state.shown = state.shown.filter((t) => t > now - 2000);
      const frames = state.pending.splice(0).map(([rtp, t]) => [rtp, Math.max(0, now - t)]);
      if (state.vid) {
        try {
          state.fig = await post("/video/presented", token, { vid: state.vid, frames });
        } catch (e) {
          state.error = String(e);
        }
      }
      const fig = state.fig || {};
      const eyes = fig.eyes || 2;
      const lat = fig.latency_ms || null;
      onStats({
        available: true, fps: state.shown.length / 2,
        latency_ms: lat ? lat.p50 : null, latency_p99_ms: lat ? lat.p99 : null,
        size_px: video.videoWidth ? [video.videoWidth / eyes, video.videoHeight]
          : (fig.size_px || null),
        eyes, stale: !!fig.stale || performance.now() - state.lastFrame > 1000,
        state: state.pc ? state.pc.connectionState : "reconnecting", error: state.error,
      });
    }

    video.requestVideoFrameCallback(onFrame);
    const timer = setInterval(report, 250);
    connect();
    return {
      stop() {
        state.stopped = true;
        clearInterval(timer);
        if (state.pc) state.pc.close();
      },
      get vid() { return state.vid; },
    };
  }

  window.stereotrackVideo = { start, readStamp };
})();
