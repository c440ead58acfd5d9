// aaslip explore: the page. Plain JS, no library; everything comes from the aaslip binary.
'use strict';

const COLORS = { aslip: '#1f77b4', aaslip: '#e6550d' };
const MODELS = ['aslip', 'aaslip'];
const $ = (id) => document.getElementById(id);

// One id per page: the server coalesces and warm-starts each page's solves together.
const PAGE = Array.from(crypto.getRandomValues(new Uint8Array(12)), (b) => b.toString(16).padStart(2, '0')).join('');

const state = {
  spec: null,
  values: {},        // parameter name -> value as typed (string) or slid (number)
  seq: 0,            // sequence number of the latest input
  inflight: false,   // a live solve is on its way
  again: false,      // an input came while it was
  live: null,        // last live solve (both models)
  liveSeq: -1,
  util: null,        // last utility (what `aaslip utility` gives)
  utilSeq: -1,
  strip: [],         // points of the U strip
  stripKey: '',
  stripAbort: null,
  settleTimer: 0,
  playing: true,
  phase: 0,
  lastTick: 0,
  dirty: true,
  events: [],        // inputs not yet shown: {seq, t}
};
// For the browser test and the curious: input-to-frame latencies in ms, frames drawn.
window.explore = { latencies: [], frames: 0, state };

function fmt(v, digits) {
  return (typeof v === 'number' && isFinite(v)) ? v.toFixed(digits) : '—';
}

// ---------- controls ----------

async function init() {
  const res = await fetch('/api/params');
  const spec = await res.json();
  state.spec = spec;
  const box = $('sliders');
  for (const s of spec.sliders) {
    const row = document.createElement('label');
    row.className = 'row';
    row.title = `${s.flag}: ${s.help}`;
    row.innerHTML = `<span class="name">${s.name}</span>`;
    const range = document.createElement('input');
    Object.assign(range, { type: 'range', min: s.min, max: s.max, step: s.step, value: s.default, id: `slider-${s.name}` });
    const num = document.createElement('input');
    Object.assign(num, { type: 'number', step: s.step, value: s.default, id: `number-${s.name}` });
    if (s.name === 'knots') { num.min = 3; num.max = spec.max_knots; }
    range.addEventListener('input', () => {
      num.value = range.value;
      state.values[s.name] = Number(range.value);
      changed();
    });
    num.addEventListener('change', () => {
      // The number box takes anything the CLI takes; the server says what is wrong otherwise.
      state.values[s.name] = num.value.trim();
      const v = Number(num.value);
      if (isFinite(v)) range.value = v;
      changed();
    });
    row.append(range, num);
    box.append(row);
    state.values[s.name] = s.default;
  }
  const method = $('method');
  for (const m of spec.method.values) method.add(new Option(m, m, m === spec.method.default, m === spec.method.default));
  state.values.method = spec.method.default;
  method.addEventListener('change', () => { state.values.method = method.value; changed(); });

  $('play').addEventListener('click', () => {
    state.playing = !state.playing;
    $('play').textContent = state.playing ? 'pause' : 'play';
    state.lastTick = 0;
  });
  $('scrub').addEventListener('input', () => {
    state.playing = false;
    $('play').textContent = 'play';
    state.phase = Number($('scrub').value) / 1000;
    state.dirty = true;
  });
  $('copy').addEventListener('click', copyCommand);
  $('download-json').addEventListener('click', downloadJson);
  $('download-csv').addEventListener('click', downloadCsv);
  requestAnimationFrame(frame);
  changed();
}

function requestBody(seq) {
  return JSON.stringify({ page: PAGE, seq, params: state.values });
}

function changed() {
  state.seq += 1;
  state.events.push({ seq: state.seq, t: performance.now() });
  if (state.events.length > 1000) state.events.shift();
  if (state.inflight) state.again = true; else solveLive();
  clearTimeout(state.settleTimer);
  state.settleTimer = setTimeout(settled, 300);
  showSource();
}

async function post(path, seq) {
  const res = await fetch(path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: requestBody(seq) });
  const data = await res.json().catch(() => ({ error: `HTTP ${res.status}` }));
  if (!res.ok) throw new Error(data.error || `HTTP ${res.status}`);
  return data;
}

// Only one live solve in flight: inputs meanwhile are coalesced into the next one.
async function solveLive() {
  state.inflight = true;
  const seq = state.seq;
  try {
    const data = await post('/api/solve', seq);
    if (!data.stale && seq > state.liveSeq) {
      state.live = data;
      state.liveSeq = seq;
      $('request-error').textContent = '';
      state.dirty = true;
    }
  } catch (e) {
    if (seq === state.seq) showRequestError(e.message, seq);
  } finally {
    state.inflight = false;
    if (state.again) { state.again = false; solveLive(); }
  }
}

function showRequestError(message, seq) {
  $('request-error').textContent = `error: ${message}`;
  // The input was answered, by an error: count it as shown.
  state.events = state.events.filter((e) => e.seq > seq);
}

// Once the sliders rest: what `aaslip utility` gives, and the strip if it is out of date.
async function settled() {
  const seq = state.seq;
  try {
    const data = await post('/api/utility', seq);
    if (!data.stale && seq === state.seq) { state.util = data; state.utilSeq = seq; state.dirty = true; showSource(); }
  } catch (e) {
    if (seq === state.seq) showRequestError(e.message, seq);
    return;
  }
  const { apex_height, ...others } = state.values;
  const key = JSON.stringify(others);
  if (key !== state.stripKey) { state.stripKey = key; runStrip(seq); }
}

async function runStrip(seq) {
  if (state.stripAbort) state.stripAbort.abort();
  const abort = new AbortController();
  state.stripAbort = abort;
  state.strip = [];
  $('strip-status').textContent = 'computing U along apex height…';
  try {
    const res = await fetch('/api/strip', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: requestBody(seq), signal: abort.signal });
    if (!res.ok) { const d = await res.json().catch(() => ({})); throw new Error(d.error || `HTTP ${res.status}`); }
    const reader = res.body.getReader();
    const decoder = new TextDecoder();
    let buf = '';
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      buf += decoder.decode(value, { stream: true });
      let nl;
      while ((nl = buf.indexOf('\n')) >= 0) {
        const line = buf.slice(0, nl); buf = buf.slice(nl + 1);
        if (!line.trim()) continue;
        const p = JSON.parse(line);
        if (p.done) { $('strip-status').textContent = `U against apex height, ${state.strip.length} points (each what aaslip utility gives)`; continue; }
        state.strip[p.index] = p;
        $('strip-status').textContent = `computing U along apex height… ${state.strip.filter(Boolean).length} of ${p.count}`;
        state.dirty = true;
      }
    }
  } catch (e) {
    if (e.name !== 'AbortError') $('strip-status').textContent = `strip: ${e.message}`;
  }
}

// The big numbers: the utility's once it answers for the current inputs, the live solve's before.
function showSource() {
  const util = state.util && state.utilSeq === state.seq ? state.util : null;
  const live = state.live;
  const src = util || live;
  if (!src) return;
  for (const m of MODELS) {
    const g = src[m];
    const ok = g.status === 'optimal';
    const el = $(`cot-${m}`);
    el.textContent = ok ? fmt(g.cot, 6) : 'failed';
    el.dataset.value = ok ? String(g.cot) : '';
    const st = $(`status-${m}`);
    st.textContent = ok ? `${g.words}; ${g.family}, ${g.iterations} iterations` : `${g.status}: ${g.words}`;
    st.classList.toggle('bad', !ok);
  }
  const u = src.utility_percent;
  $('utility').textContent = (typeof u === 'number') ? `${fmt(u, 3)} %` : 'n/a';
  $('utility').dataset.value = (typeof u === 'number') ? String(u) : '';
  $('source').textContent = util
    ? 'from aaslip utility: every guess, both models from each other, polished'
    : (typeof u === 'number' ? 'live: warm-started along the drag' : 'no utility: a model did not converge');
  $('source').dataset.kind = util ? 'utility' : 'live';
  $('source').dataset.seq = String(util ? state.utilSeq : state.liveSeq);
  $('command').textContent = src.command;
}

// ---------- copy and download ----------

async function copyCommand() {
  const cmd = state.live ? state.live.command : '';
  try { await navigator.clipboard.writeText(cmd); $('copy').textContent = 'copied'; }
  catch (_) {
    const r = document.createRange(); r.selectNodeContents($('command'));
    const sel = getSelection(); sel.removeAllRanges(); sel.addRange(r);
    $('copy').textContent = 'selected: press Ctrl-C';
  }
  setTimeout(() => { $('copy').textContent = 'copy as CLI command'; }, 1500);
}

function current() {
  return state.util && state.utilSeq === state.seq ? state.util : state.live;
}

function save(name, type, text) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement('a');
  a.href = url; a.download = name; document.body.append(a); a.click(); a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

function downloadJson() {
  const src = current();
  if (!src) return;
  save('aaslip-explore.json', 'application/json', JSON.stringify({ tool: 'aaslip explore', command: src.command, params: state.values, ...src }, null, 2));
}

function downloadCsv() {
  const src = current();
  if (!src) return;
  const cols = ['t', 'x', 'y', 'vx', 'vy', 'r0', 'r0_dot', 'r0_ddot', 'tau', 'leg_force', 'cop'];
  let text = `# aaslip explore: ${src.command}\n# ${MODELS.map((m) => `${m} ${src[m].status} cot ${src[m].cot}`).join(', ')}\nmodel,${cols.join(',')}\n`;
  for (const m of MODELS) for (const k of src[m].knots) text += `${m},${cols.map((c) => k[c]).join(',')}\n`;
  save('aaslip-explore.csv', 'text/csv', text);
}

// ---------- the gait in space ----------

// The cycle apex -> touchdown -> stance -> liftoff -> apex of one gait, as a function of phase.
function cycle(g) {
  const ks = g.knots;
  if (!ks || ks.length < 2 || g.status !== 'optimal') return null;
  const grav = g.params.gravity, v = g.apex_velocity, T = g.stance_time;
  const td = ks[0], lo = ks[ks.length - 1];
  const t1 = Math.max(0, -td.vy / grav), t2 = Math.max(0, lo.vy / grav);
  const total = t1 + T + t2;
  return {
    g, total, t1, T, t2,
    at(phase) {
      const t = phase * total;
      if (t < t1) { // falling from the apex, leg held at its touchdown angle
        const dt = t1 - t;
        return { x: td.x - v * dt, y: td.y - td.vy * dt - 0.5 * grav * dt * dt, leg: [td.x, td.y], r0: td.r0, stance: false, k: null };
      }
      if (t <= t1 + T) {
        const s = t - t1;
        const h = T / (ks.length - 1);
        const i = Math.min(ks.length - 2, Math.floor(s / h)), f = Math.min(1, (s - i * h) / h);
        const k = {};
        for (const key of Object.keys(ks[i])) k[key] = ks[i][key] + f * (ks[i + 1][key] - ks[i][key]);
        return { x: k.x, y: k.y, leg: null, r0: k.r0, stance: true, k, s };
      }
      const dt = t - t1 - T; // rising to the next apex
      return { x: lo.x + v * dt, y: lo.y + lo.vy * dt - 0.5 * grav * dt * dt, leg: [lo.x, lo.y], r0: lo.r0, stance: false, k: null };
    },
  };
}

function drawAnim(cycles) {
  const cv = $('anim'), ctx = cv.getContext('2d');
  const W = cv.width, H = cv.height;
  ctx.clearRect(0, 0, W, H);
  const lens = cycles.map((c) => c.g.params.leg_length);
  const l0 = Math.max(...lens, 1e-9);
  let xmin = -0.3 * l0, xmax = 0.3 * l0, ymax = 1.1 * l0;
  for (const c of cycles) {
    for (let i = 0; i <= 40; i++) { const p = c.at(i / 40); xmin = Math.min(xmin, p.x); xmax = Math.max(xmax, p.x); ymax = Math.max(ymax, p.y); }
  }
  const pad = 24, scale = Math.min((W - 2 * pad) / (xmax - xmin), (H - 2 * pad) / (ymax * 1.08));
  const X = (x) => pad + (x - xmin) * scale + ((W - 2 * pad) - (xmax - xmin) * scale) / 2;
  const Y = (y) => H - pad - y * scale;
  ctx.strokeStyle = '#888'; ctx.lineWidth = 1;
  ctx.beginPath(); ctx.moveTo(0, Y(0)); ctx.lineTo(W, Y(0)); ctx.stroke();
  for (const c of cycles) {
    const m = c.g.model, col = COLORS[m];
    // The body's path: flight arcs dashed, stance solid.
    ctx.strokeStyle = col; ctx.lineWidth = 1.5;
    for (const [a, b, dash] of [[0, c.t1 / c.total, [5, 4]], [c.t1 / c.total, (c.t1 + c.T) / c.total, []], [(c.t1 + c.T) / c.total, 1, [5, 4]]]) {
      ctx.setLineDash(dash); ctx.beginPath();
      for (let i = 0; i <= 60; i++) { const p = c.at(a + (b - a) * i / 60); if (i) ctx.lineTo(X(p.x), Y(p.y)); else ctx.moveTo(X(p.x), Y(p.y)); }
      ctx.stroke();
    }
    ctx.setLineDash([]);
    const p = c.at(state.phase);
    // The foot (ankle at the origin in stance; below the body at its leg angle in flight).
    const ankle = p.stance ? [0, 0] : [p.x - p.leg[0] * p.r0 / Math.hypot(p.leg[0], p.leg[1]), p.y - p.leg[1] * p.r0 / Math.hypot(p.leg[0], p.leg[1])];
    const lf = c.g.params.foot_length;
    if (m === 'aaslip') {
      ctx.strokeStyle = col; ctx.lineWidth = 4;
      ctx.beginPath(); ctx.moveTo(X(ankle[0] - lf / 2), Y(ankle[1])); ctx.lineTo(X(ankle[0] + lf / 2), Y(ankle[1])); ctx.stroke();
    }
    spring(ctx, X(ankle[0]), Y(ankle[1]), X(p.x), Y(p.y), col);
    if (p.stance && m === 'aaslip') { // the centre of pressure, heel (-lf/2) to toe (+lf/2)
      const cx = X(p.k.cop);
      ctx.fillStyle = '#000';
      ctx.beginPath(); ctx.moveTo(cx, Y(0) + 2); ctx.lineTo(cx - 6, Y(0) + 12); ctx.lineTo(cx + 6, Y(0) + 12); ctx.fill();
    }
    ctx.fillStyle = col;
    ctx.beginPath(); ctx.arc(X(p.x), Y(p.y), 9, 0, 2 * Math.PI); ctx.fill();
  }
  const c0 = cycles[cycles.length - 1];
  const pt = c0.at(state.phase);
  $('phase-label').textContent = `phase ${state.phase.toFixed(2)}${pt.stance ? `, stance t = ${pt.s.toFixed(3)}` : ', flight'}`;
}

// A leg spring from (x0, y0) to (x1, y1): straight ends and a zigzag that squeezes as it shortens.
function spring(ctx, x0, y0, x1, y1, col) {
  const dx = x1 - x0, dy = y1 - y0, len = Math.hypot(dx, dy) || 1;
  const ux = dx / len, uy = dy / len, nx = -uy, ny = ux;
  ctx.strokeStyle = col; ctx.lineWidth = 2;
  ctx.beginPath(); ctx.moveTo(x0, y0);
  const a = 0.25, b = 0.75, turns = 10;
  ctx.lineTo(x0 + ux * len * a, y0 + uy * len * a);
  for (let i = 1; i <= turns; i++) {
    const f = a + (b - a) * (i - 0.5) / turns, side = (i % 2 ? 1 : -1) * 7;
    ctx.lineTo(x0 + ux * len * f + nx * side, y0 + uy * len * f + ny * side);
  }
  ctx.lineTo(x0 + ux * len * b, y0 + uy * len * b);
  ctx.lineTo(x1, y1); ctx.stroke();
}

// ---------- plots against stance time ----------

function plot(id, title, key, cycles, stanceT) {
  const cv = $(id), ctx = cv.getContext('2d');
  const W = cv.width, H = cv.height, L = 46, R = 8, T = 18, B = 22;
  ctx.clearRect(0, 0, W, H);
  let ymin = Infinity, ymax = -Infinity, tmax = 0;
  for (const c of cycles) for (const k of c.g.knots) { ymin = Math.min(ymin, k[key]); ymax = Math.max(ymax, k[key]); tmax = Math.max(tmax, k.t); }
  if (!isFinite(ymin)) return;
  if (ymax - ymin < 1e-9) { ymin -= 0.5; ymax += 0.5; }
  const X = (t) => L + t / (tmax || 1) * (W - L - R), Y = (y) => T + (ymax - y) / (ymax - ymin) * (H - T - B);
  ctx.fillStyle = '#222'; ctx.font = '12px system-ui, sans-serif';
  ctx.fillText(title, L, 13);
  ctx.fillStyle = '#666'; ctx.font = '10px system-ui, sans-serif';
  ctx.fillText(tick(ymax), 2, Y(ymax) + 4); ctx.fillText(tick(ymin), 2, Y(ymin));
  ctx.fillText('0', L, H - 6); ctx.fillText(`stance time ${tmax.toFixed(3)}`, W - R - 100, H - 6);
  ctx.strokeStyle = '#ccc'; ctx.strokeRect(L, T, W - L - R, H - T - B);
  if (ymin < 0 && ymax > 0) { ctx.beginPath(); ctx.moveTo(L, Y(0)); ctx.lineTo(W - R, Y(0)); ctx.stroke(); }
  for (const c of cycles) {
    ctx.strokeStyle = COLORS[c.g.model]; ctx.lineWidth = 1.5; ctx.beginPath();
    c.g.knots.forEach((k, i) => { if (i) ctx.lineTo(X(k.t), Y(k[key])); else ctx.moveTo(X(k.t), Y(k[key])); });
    ctx.stroke();
  }
  if (stanceT !== null) { ctx.strokeStyle = '#999'; ctx.beginPath(); ctx.moveTo(X(stanceT), T); ctx.lineTo(X(stanceT), H - B); ctx.stroke(); }
}

// An axis label: three significant digits, rounding-error values as 0.
function tick(v) {
  return Math.abs(v) < 1e-9 ? '0' : Number(v.toPrecision(3)).toString();
}

function drawStrip() {
  const cv = $('strip'), ctx = cv.getContext('2d');
  const W = cv.width, H = cv.height, L = 46, R = 10, T = 18, B = 24;
  ctx.clearRect(0, 0, W, H);
  const pts = state.strip.filter((p) => p && typeof p.utility_percent === 'number');
  const hmin = 0.6, hmax = 1.2;
  let umin = 0, umax = 1;
  for (const p of pts) { umin = Math.min(umin, p.utility_percent); umax = Math.max(umax, p.utility_percent); }
  const X = (h) => L + (h - hmin) / (hmax - hmin) * (W - L - R), Y = (u) => T + (umax - u) / (umax - umin) * (H - T - B);
  ctx.fillStyle = '#222'; ctx.font = '12px system-ui, sans-serif';
  ctx.fillText('ankle utility U (%) against apex height, the other parameters as set', L, 13);
  ctx.fillStyle = '#666'; ctx.font = '10px system-ui, sans-serif';
  ctx.fillText(tick(umax), 2, Y(umax) + 4); ctx.fillText(tick(umin), 2, Y(umin));
  for (const h of [0.6, 0.8, 1.0, 1.2]) ctx.fillText(h.toFixed(1), X(h) - 8, H - 8);
  ctx.strokeStyle = '#ccc'; ctx.strokeRect(L, T, W - L - R, H - T - B);
  ctx.beginPath(); ctx.moveTo(L, Y(0)); ctx.lineTo(W - R, Y(0)); ctx.stroke();
  ctx.strokeStyle = '#2ca02c'; ctx.fillStyle = '#2ca02c'; ctx.lineWidth = 1.5; ctx.beginPath();
  pts.forEach((p, i) => { if (i) ctx.lineTo(X(p.apex_height), Y(p.utility_percent)); else ctx.moveTo(X(p.apex_height), Y(p.utility_percent)); });
  ctx.stroke();
  for (const p of pts) { ctx.beginPath(); ctx.arc(X(p.apex_height), Y(p.utility_percent), 2.5, 0, 2 * Math.PI); ctx.fill(); }
  const h = Number(state.values.apex_height);
  if (isFinite(h) && h >= hmin && h <= hmax) {
    ctx.strokeStyle = '#000'; ctx.setLineDash([3, 3]); ctx.beginPath(); ctx.moveTo(X(h), T); ctx.lineTo(X(h), H - B); ctx.stroke(); ctx.setLineDash([]);
  }
}

// ---------- the frame loop ----------

function frame(now) {
  const src = current();
  const cycles = src ? MODELS.map((m) => cycle(src[m])).filter(Boolean) : [];
  if (state.playing && cycles.length) {
    const total = cycles[cycles.length - 1].total;
    if (state.lastTick) state.phase = (state.phase + (now - state.lastTick) / 1000 / Math.max(total, 0.1)) % 1;
    state.lastTick = now;
    $('scrub').value = Math.round(state.phase * 1000);
    state.dirty = true;
  }
  if (state.dirty) {
    state.dirty = false;
    showSource();
    if (cycles.length) {
      drawAnim(cycles);
      const p = cycles[cycles.length - 1].at(state.phase);
      const st = p.stance ? p.s : null;
      plot('plot-force', 'leg force F', 'leg_force', cycles, st);
      plot('plot-tau', 'ankle torque τ', 'tau', cycles, st);
      plot('plot-r0', 'leg set point r0', 'r0', cycles, st);
      plot('plot-cop', 'centre of pressure (heel −lf/2, toe +lf/2)', 'cop', cycles, st);
    } else {
      const ctx = $('anim').getContext('2d');
      ctx.clearRect(0, 0, $('anim').width, $('anim').height);
      ctx.fillStyle = '#b00020'; ctx.font = '14px system-ui, sans-serif';
      ctx.fillText(src ? 'no converged gait to draw: see the status above' : 'solving…', 20, 30);
    }
    drawStrip();
    window.explore.frames += 1;
    // Inputs answered by the gait now on screen: from the event to this frame.
    const shown = Math.max(state.liveSeq, state.utilSeq);
    const t = performance.now();
    while (state.events.length && state.events[0].seq <= shown) window.explore.latencies.push(t - state.events.shift().t);
  }
  requestAnimationFrame(frame);
}

init().catch((e) => { $('request-error').textContent = `error: ${e.message}`; });
