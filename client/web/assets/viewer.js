// eddy-web viewer: one session's particles in WebGL2, streamed over a
// WebSocket as binary frames (client/web/frame_format.h documents the
// layout), with the session's obstacles and domain box, an orbit camera,
// trails, an overlay and controls that call the gateway's JSON endpoints
// (UpdateSession / StepSession, so every client of the session sees them).
'use strict';

(function () {
  const sessionId = decodeURIComponent(location.pathname.slice('/sessions/'.length));
  const $ = (id) => document.getElementById(id);
  document.title = 'eddy ' + sessionId;

  // What the overlay shows; tests read it as window.eddyStats.
  const stats = {
    link: 'connecting', error: '', frames: 0, skipped: 0, fps: 0, shown: 0, total: 0,
    step: 0, time: 0, sequence: 0, runState: '', targetRate: 0, viewers: 0, draws: 0,
    densityCv: NaN,
  };
  window.eddyStats = stats;

  // ---- Colour map: shared by the shader and the legend (a 5-stop ramp
  // close to viridis, slow particles dark blue, fast ones yellow).
  const RAMP = [[0.267, 0.005, 0.329], [0.230, 0.322, 0.546], [0.128, 0.567, 0.551],
                [0.369, 0.789, 0.383], [0.993, 0.906, 0.144]];
  function rampColour(t) {
    const x = Math.min(Math.max(t, 0), 1) * (RAMP.length - 1);
    const i = Math.min(Math.floor(x), RAMP.length - 2), f = x - i;
    return RAMP[i].map((c, k) => c + (RAMP[i + 1][k] - c) * f);
  }
  const rampGlsl = RAMP.map((c) => `vec3(${c.join(',')})`).join(',');

  // ---- WebGL2
  const canvas = $('view');
  const gl = canvas.getContext('webgl2', { preserveDrawingBuffer: true, antialias: true });
  if (!gl) {
    showStatus('This browser has no WebGL2.');
    return;
  }

  const POINT_VS = `#version 300 es
layout(location = 0) in vec3 a_pos;    // world units, or [0,1] (quantized16, normalised)
layout(location = 1) in float a_speed; // |v|, or [0,1] of max_speed (quantized16)
uniform mat4 u_mvp;
uniform vec3 u_min, u_max;
uniform bool u_quantized;
uniform float u_speed_scale;  // maps a_speed to [0,1] of the legend
uniform float u_point_size;
out float v_t;
void main() {
  vec3 p = u_quantized ? mix(u_min, u_max, a_pos) : a_pos;
  gl_Position = u_mvp * vec4(p, 1.0);
  gl_PointSize = u_point_size;
  v_t = clamp(a_speed * u_speed_scale, 0.0, 1.0);
}`;
  const POINT_FS = `#version 300 es
precision mediump float;
in float v_t;
uniform float u_alpha;
out vec4 colour;
const vec3 RAMP[5] = vec3[5](${rampGlsl});
void main() {
  vec2 d = gl_PointCoord - 0.5;
  if (dot(d, d) > 0.25) discard;
  float x = v_t * 4.0;
  int i = min(int(x), 3);
  colour = vec4(mix(RAMP[i], RAMP[i + 1], x - float(i)), u_alpha);
}`;
  const LINE_VS = `#version 300 es
layout(location = 0) in vec3 a_pos;
uniform mat4 u_mvp;
void main() { gl_Position = u_mvp * vec4(a_pos, 1.0); }`;
  const LINE_FS = `#version 300 es
precision mediump float;
uniform vec4 u_colour;
out vec4 colour;
void main() { colour = u_colour; }`;

  function program(vsText, fsText) {
    const compile = (type, text) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, text);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, compile(gl.VERTEX_SHADER, vsText));
    gl.attachShader(p, compile(gl.FRAGMENT_SHADER, fsText));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    const uniforms = {};
    const n = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
    for (let i = 0; i < n; ++i) {
      const name = gl.getActiveUniform(p, i).name;
      uniforms[name] = gl.getUniformLocation(p, name);
    }
    return { p, u: uniforms };
  }
  const points = program(POINT_VS, POINT_FS);
  const lines = program(LINE_VS, LINE_FS);

  // ---- Trails: the last TRAIL frames stay on the GPU and are drawn fainter.
  const TRAIL = 12;
  const history = [];  // newest last: {vao, pos, speed, count, quantized, min, max, scale}
  const spare = [];
  function uploadFrame(f) {
    const slot = history.length >= TRAIL ? history.shift() : (spare.pop() || {
      vao: gl.createVertexArray(), pos: gl.createBuffer(), speed: gl.createBuffer() });
    gl.bindVertexArray(slot.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, slot.pos);
    gl.bufferData(gl.ARRAY_BUFFER, f.positions, gl.STREAM_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, f.quantized ? gl.UNSIGNED_SHORT : gl.FLOAT, f.quantized, 0, 0);
    if (f.speed) {
      gl.bindBuffer(gl.ARRAY_BUFFER, slot.speed);
      gl.bufferData(gl.ARRAY_BUFFER, f.speed, gl.STREAM_DRAW);
      gl.enableVertexAttribArray(1);
      gl.vertexAttribPointer(1, 1, f.quantized ? gl.UNSIGNED_SHORT : gl.FLOAT, f.quantized, 0, 0);
    } else {
      gl.disableVertexAttribArray(1);
      gl.vertexAttrib1f(1, 0);
    }
    gl.bindVertexArray(null);
    Object.assign(slot, { count: f.count, quantized: f.quantized, min: f.min, max: f.max,
                          speedScale: f.speedScale });
    history.push(slot);
  }

  // ---- Outlines: the domain box and the obstacles, as line segments.
  const outline = { vao: gl.createVertexArray(), buf: gl.createBuffer(), domain: 0, obstacles: 0 };
  function boxEdges(out, lo, hi) {
    const c = (i) => [i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]];
    for (let i = 0; i < 8; ++i) {
      for (const bit of [1, 2, 4]) if (!(i & bit)) out.push(...c(i), ...c(i | bit));
    }
  }
  function circle(out, centre, r, a, b, segments) {
    for (let i = 0; i < segments; ++i) {
      for (const k of [i, i + 1]) {
        const t = (2 * Math.PI * k) / segments;
        out.push(...[0, 1, 2].map((j) => centre[j] + r * (Math.cos(t) * a[j] + Math.sin(t) * b[j])));
      }
    }
  }
  const vec = (v) => [v ? v.x || 0 : 0, v ? v.y || 0 : 0, v ? v.z || 0 : 0];
  let sceneKey = '';
  let domain = { min: [-2, -2, -2], max: [2, 2, 2] }, dimension = 3;
  function updateOutlines(session) {
    const config = session.config || {};
    const box = config.domain_box || {};
    dimension = (config.field && config.field.dimension) || 3;
    domain = { min: vec(box.min), max: vec(box.max) };
    if (dimension === 2) { domain.min[2] = 0; domain.max[2] = 0; }
    const shapes = [];
    for (const term of (config.field && config.field.terms) || []) {
      const obstacles = term.curl && term.curl.obstacles;
      for (const s of (obstacles && obstacles.shapes) || []) shapes.push(s);
    }
    const key = JSON.stringify([domain, shapes]);
    if (key === sceneKey) return;
    sceneKey = key;
    const data = [];
    boxEdges(data, domain.min, domain.max);
    outline.domain = data.length / 3;
    for (const s of shapes) {
      const c = vec(s.center);
      if (s.kind === 'SHAPE_KIND_SPHERE') {
        circle(data, c, s.radius, [1, 0, 0], [0, 1, 0], 48);
        if (dimension === 3) {
          circle(data, c, s.radius, [1, 0, 0], [0, 0, 1], 48);
          circle(data, c, s.radius, [0, 1, 0], [0, 0, 1], 48);
        }
      } else if (s.kind === 'SHAPE_KIND_BOX') {
        const h = vec(s.half_extents);
        if (dimension === 2) h[2] = 0;
        boxEdges(data, [c[0] - h[0], c[1] - h[1], c[2] - h[2]], [c[0] + h[0], c[1] + h[1], c[2] + h[2]]);
      }
    }
    outline.obstacles = data.length / 3 - outline.domain;
    gl.bindVertexArray(outline.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, outline.buf);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(data), gl.STATIC_DRAW);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    gl.bindVertexArray(null);
    if (!camera.placed) placeCamera();
  }

  // ---- Camera: orbit about a target (left drag), pan (right or shift
  // drag), zoom (wheel).
  const camera = { yaw: 0.6, pitch: 0.45, distance: 8, target: [0, 0, 0], placed: false };
  function placeCamera() {
    const size = Math.hypot(...[0, 1, 2].map((i) => domain.max[i] - domain.min[i]));
    camera.target = [0, 1, 2].map((i) => (domain.min[i] + domain.max[i]) / 2);
    camera.distance = 1.2 * size + 0.5;
    if (dimension === 2) { camera.yaw = 0; camera.pitch = 0; }
    camera.placed = true;
  }
  function eyeBasis() {
    const cp = Math.cos(camera.pitch), sp = Math.sin(camera.pitch);
    const forward = [-Math.sin(camera.yaw) * cp, -sp, -Math.cos(camera.yaw) * cp];
    const right = [Math.cos(camera.yaw), 0, -Math.sin(camera.yaw)];
    const up = [right[1] * forward[2] - right[2] * forward[1], right[2] * forward[0] - right[0] * forward[2],
                right[0] * forward[1] - right[1] * forward[0]];
    return { forward, right, up };
  }
  // Column-major 4x4 (as WebGL takes them): projection * view.
  function viewProjection() {
    const { forward: f, right: r, up: u } = eyeBasis();
    const eye = [0, 1, 2].map((i) => camera.target[i] - f[i] * camera.distance);
    const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const view = [r[0], u[0], -f[0], 0, r[1], u[1], -f[1], 0, r[2], u[2], -f[2], 0,
                  -dot(r, eye), -dot(u, eye), dot(f, eye), 1];
    const aspect = canvas.width / Math.max(canvas.height, 1);
    const near = camera.distance / 100, far = camera.distance * 10;
    const t = 1 / Math.tan((45 * Math.PI) / 360);
    const proj = [t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (far + near) / (near - far), -1,
                  0, 0, (2 * far * near) / (near - far), 0];
    const m = new Float32Array(16);
    for (let c = 0; c < 4; ++c) {
      for (let rr = 0; rr < 4; ++rr) {
        let s = 0;
        for (let k = 0; k < 4; ++k) s += proj[k * 4 + rr] * view[c * 4 + k];
        m[c * 4 + rr] = s;
      }
    }
    return m;
  }
  let drag = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('mousedown', (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey };
  });
  window.addEventListener('mouseup', () => { drag = null; });
  window.addEventListener('mousemove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan) {
      const { right, up } = eyeBasis();
      const k = (camera.distance * 0.8) / canvas.clientHeight;
      for (let i = 0; i < 3; ++i) camera.target[i] += (-dx * right[i] + dy * up[i]) * k;
    } else {
      camera.yaw -= dx * 0.005;
      camera.pitch = Math.max(-1.55, Math.min(1.55, camera.pitch + dy * 0.005));
    }
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    camera.distance = Math.max(0.05, Math.min(1e4, camera.distance * Math.exp(e.deltaY * 0.001)));
  }, { passive: false });

  // ---- Drawing, once per animation frame.
  function draw() {
    const w = Math.floor(canvas.clientWidth * devicePixelRatio);
    const h = Math.floor(canvas.clientHeight * devicePixelRatio);
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    gl.viewport(0, 0, canvas.width, canvas.height);
    gl.clearColor(0.067, 0.078, 0.094, 1);
    gl.clear(gl.COLOR_BUFFER_BIT);
    const mvp = viewProjection();
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);

    gl.useProgram(lines.p);
    gl.uniformMatrix4fv(lines.u.u_mvp, false, mvp);
    gl.bindVertexArray(outline.vao);
    gl.uniform4f(lines.u.u_colour, 0.55, 0.6, 0.68, 0.6);
    gl.drawArrays(gl.LINES, 0, outline.domain);

    gl.useProgram(points.p);
    gl.uniformMatrix4fv(points.u.u_mvp, false, mvp);
    const trails = $('trails').checked;
    const first = trails ? 0 : Math.max(history.length - 1, 0);
    for (let i = first; i < history.length; ++i) {
      const f = history[i];
      const age = history.length - 1 - i;  // 0 = newest
      gl.uniform3fv(points.u.u_min, f.min);
      gl.uniform3fv(points.u.u_max, f.max);
      gl.uniform1i(points.u.u_quantized, f.quantized ? 1 : 0);
      gl.uniform1f(points.u.u_speed_scale, f.speedScale);
      gl.uniform1f(points.u.u_point_size, (age === 0 ? 3 : 1.5) * devicePixelRatio);
      gl.uniform1f(points.u.u_alpha, age === 0 ? 1 : 0.35 * (1 - age / TRAIL));
      gl.bindVertexArray(f.vao);
      gl.drawArrays(gl.POINTS, 0, f.count);
    }
    // Obstacles last, over the particles: they are what the flow goes around.
    gl.useProgram(lines.p);
    gl.bindVertexArray(outline.vao);
    gl.uniform4f(lines.u.u_colour, 1.0, 0.45, 0.35, 0.95);
    if (outline.obstacles > 0) gl.drawArrays(gl.LINES, outline.domain, outline.obstacles);
    gl.bindVertexArray(null);
    ++stats.draws;
    requestAnimationFrame(draw);
  }

  // ---- Legend: the ramp, slow at the bottom.
  (function paintLegend() {
    const c = $('legend-bar').getContext('2d');
    for (let y = 0; y < 160; ++y) {
      const [r, g, b] = rampColour(1 - y / 159);
      c.fillStyle = `rgb(${r * 255},${g * 255},${b * 255})`;
      c.fillRect(0, y, 24, 1);
    }
  })();

  // ---- Frames: parse the binary header (frame_format.h) and view the
  // payload in place.
  const receiveTimes = [];
  let legendMax = 0;
  function onFrame(buffer) {
    const dv = new DataView(buffer);
    const magic = String.fromCharCode(dv.getUint8(0), dv.getUint8(1), dv.getUint8(2), dv.getUint8(3));
    if (magic !== 'EDWF' || dv.getUint16(4, true) !== 1) {
      showStatus('unknown frame format ' + magic);
      return;
    }
    const headerBytes = dv.getUint16(6, true);
    const n = dv.getUint32(48, true);
    const quantized = dv.getUint8(52) === 2;
    const hasSpeed = (dv.getUint8(54) & 1) !== 0;
    const f32 = (o) => dv.getFloat32(o, true);
    const positionsBytes = dv.getUint32(84, true);
    const positions = quantized ? new Uint16Array(buffer, headerBytes, n * 3)
                                : new Float32Array(buffer, headerBytes, n * 3);
    const speedOffset = headerBytes + positionsBytes + ((4 - (positionsBytes % 4)) % 4);
    let speed = null, maxSpeed = f32(80);
    if (hasSpeed) {
      speed = quantized ? new Uint16Array(buffer, speedOffset, n) : new Float32Array(buffer, speedOffset, n);
      if (!quantized && !(maxSpeed > 0)) {
        maxSpeed = 0;
        for (let i = 0; i < n; ++i) maxSpeed = Math.max(maxSpeed, speed[i]);
      }
    }
    // quantized16 speeds arrive as [0,1] of max_speed; float32 as |v|.
    legendMax = maxSpeed;
    uploadFrame({ positions, speed, count: n, quantized,
                  min: [f32(56), f32(60), f32(64)], max: [f32(68), f32(72), f32(76)],
                  speedScale: quantized ? 1 : (maxSpeed > 0 ? 1 / maxSpeed : 0) });
    stats.frames += 1;
    stats.sequence = Number(dv.getBigUint64(8, true));
    stats.step = Number(dv.getBigInt64(16, true));
    stats.time = dv.getFloat64(24, true);
    stats.skipped += Number(dv.getBigUint64(32, true));
    stats.total = Number(dv.getBigUint64(40, true));
    stats.shown = n;
    // Snapshot.density_cv (frame_format.h: f64 at 96 in a 104-byte header).
    stats.densityCv = headerBytes >= 104 ? dv.getFloat64(96, true) : NaN;
    const now = performance.now();
    receiveTimes.push(now);
    while (receiveTimes.length && now - receiveTimes[0] > 1000) receiveTimes.shift();
  }

  // ---- The WebSocket: reconnects with backoff (0.25 s doubling to 5 s,
  // reset by a frame); changing a stream option reconnects at once.
  let socket = null, backoff = 250, retryTimer = null;
  function streamUrl() {
    const q = new URLSearchParams({ id: sessionId, rate: $('fps').value,
                                    max_particles: $('cap').value, encoding: $('encoding').value });
    return (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws?' + q;
  }
  function connect() {
    clearTimeout(retryTimer);
    if (socket) { socket.onclose = null; socket.close(); }
    stats.link = 'connecting';
    const ws = new WebSocket(streamUrl());
    ws.binaryType = 'arraybuffer';
    socket = ws;
    ws.onmessage = (event) => {
      if (typeof event.data === 'string') {  // the gateway's reason for closing
        try {
          const e = JSON.parse(event.data);
          stats.error = e.code + ': ' + e.error;
        } catch (err) {
          stats.error = event.data;
        }
        return;
      }
      if (stats.link !== 'streaming') { stats.link = 'streaming'; stats.error = ''; showStatus(''); }
      backoff = 250;
      onFrame(event.data);
    };
    ws.onclose = () => {
      if (socket !== ws) return;
      stats.link = 'disconnected';
      showStatus('stream closed' + (stats.error ? ': ' + stats.error : '') +
                 `; reconnecting in ${(backoff / 1000).toFixed(2)} s`);
      retryTimer = setTimeout(connect, backoff);
      backoff = Math.min(backoff * 2, 5000);
    };
  }
  for (const id of ['cap', 'encoding', 'fps']) $(id).addEventListener('change', connect);

  // ---- Controls: the gateway's JSON endpoints, i.e. eddyd's UpdateSession
  // and StepSession.
  async function call(path, params) {
    const response = await fetch(path + '?' + new URLSearchParams({ id: sessionId, ...params }),
                                 { method: params ? 'POST' : 'GET' });
    const body = await response.json();
    if (!response.ok) throw new Error(body.code + ': ' + body.error);
    return body;
  }
  function applySession(s) {
    stats.runState = s.run_state;
    stats.targetRate = s.target_rate;
    stats.viewers = s.viewers;
    $('pause').textContent = s.run_state === 'RUN_STATE_PAUSED' ? 'resume' : 'pause';
    if (document.activeElement !== $('rate')) $('rate').value = s.target_rate;
    updateOutlines(s);
  }
  async function refreshSession() {
    try {
      applySession(await call('/api/session'));
      if (stats.link === 'streaming') showStatus('');
    } catch (e) {
      showStatus('session: ' + e.message);
    }
  }
  async function control(path, params) {
    try {
      applySession(await call(path, params));
    } catch (e) {
      showStatus(e.message);
    }
  }
  let resumeState = 'running';
  $('pause').addEventListener('click', () => {
    if (stats.runState === 'RUN_STATE_PAUSED') {
      control('/api/session/update', { run_state: resumeState });
    } else {
      resumeState = stats.runState === 'RUN_STATE_AS_FAST_AS_POSSIBLE' ? 'fast' : 'running';
      control('/api/session/update', { run_state: 'paused' });
    }
  });
  $('step').addEventListener('click', () => control('/api/session/step', { steps: 1 }));
  $('rate').addEventListener('change', () =>
    control('/api/session/update', { target_rate: $('rate').value }));
  $('screenshot').addEventListener('click', () => {
    // preserveDrawingBuffer keeps the last drawn frame readable here.
    canvas.toBlob((blob) => {
      const a = document.createElement('a');
      a.href = URL.createObjectURL(blob);
      a.download = `eddy-${sessionId.replace(/[^A-Za-z0-9_-]/g, '_')}-step${stats.step}.png`;
      a.click();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
    }, 'image/png');
  });

  function showStatus(text) {
    const s = $('status');
    s.textContent = text;
    s.style.display = text ? 'block' : 'none';
  }
  function paintOverlay() {
    stats.fps = receiveTimes.filter((t) => performance.now() - t <= 1000).length;
    $('legend-max').textContent = legendMax.toPrecision(3);
    $('overlay').textContent =
      `session   ${sessionId}\n` +
      `link      ${stats.link}\n` +
      `state     ${(stats.runState || '').replace('RUN_STATE_', '').toLowerCase()}\n` +
      `step      ${stats.step}\n` +
      `time      ${stats.time.toFixed(3)} s\n` +
      `frames/s  ${stats.fps}\n` +
      `frames    ${stats.frames}\n` +
      `skipped   ${stats.skipped}\n` +
      `particles ${stats.shown} / ${stats.total}\n` +
      `density CV ${Number.isFinite(stats.densityCv) ? stats.densityCv.toFixed(4) : '-'}\n` +
      `viewers   ${stats.viewers}`;
  }

  connect();
  refreshSession();
  setInterval(refreshSession, 1000);
  setInterval(paintOverlay, 250);
  requestAnimationFrame(draw);
})();
