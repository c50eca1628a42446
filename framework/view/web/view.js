'use strict';
// Polls the CLI's view server and draws what the robot saw. Everything drawn is also summarised
// in #page-state, so a headless browser test can read what the page shows.

const COLOURS = {inlier: '#1a9e2a', outlier: '#d7301f', feature: '#8888ff', taught: '#3060c0',
                 taughtTruth: '#90a8e0', travelled: '#e08000', truth: '#20a040'};
const POLL_MS = 150;   // >= 5 updates per second while steps arrive
const PATH_MS = 1000;

const page = {frame: 0, step: 0, steps: 0, updates: 0, images_drawn: 0, image_width: 0,
              matches_drawn: 0, inliers_drawn: 0, features_drawn: 0, histogram_bins: 0,
              winning_bin: -1, conclusive: null, path_taught_points: 0,
              path_travelled_points: 0, last_shift: null, last_features: null, ended: false,
              connected: false};
let replay = false;
let playing = false;
let lastPath = 0;
let shownFrame = -1;
let wantedStep = null;

const $ = (id) => document.getElementById(id);

function publish() { $('page-state').textContent = JSON.stringify(page); }

function setStatus(text, kind) {
  const status = $('status');
  status.textContent = text;
  status.className = 'status ' + kind;
}

function query() { return replay && wantedStep !== null ? '?step=' + wantedStep : ''; }

async function getJson(url) {
  const response = await fetch(url, {cache: 'no-store'});
  if (!response.ok) throw new Error(url + ': HTTP ' + response.status);
  return response.json();
}

function drawCamera(current, image) {
  const canvas = $('camera');
  const ctx = canvas.getContext('2d');
  if (image) {
    canvas.width = image.width;
    canvas.height = image.height;
    ctx.drawImage(image, 0, 0);
    page.images_drawn += 1;
    page.image_width = image.width;
  } else {
    ctx.fillStyle = '#333';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
  }
  const features = current.features || [];
  ctx.fillStyle = COLOURS.feature;
  for (const [x, y] of features) ctx.fillRect(x - 1, y - 1, 2, 2);
  let inliers = 0;
  ctx.lineWidth = 1.5;
  for (const [vx, vy, mx, my, inlier] of current.matches || []) {
    ctx.strokeStyle = inlier ? COLOURS.inlier : COLOURS.outlier;
    ctx.beginPath();
    ctx.arc(vx, vy, 3, 0, 2 * Math.PI);
    ctx.moveTo(vx, vy);
    ctx.lineTo(mx, my);  // towards where the local map saw it
    ctx.stroke();
    if (inlier) inliers += 1;
  }
  page.features_drawn = features.length;
  page.matches_drawn = (current.matches || []).length;
  page.inliers_drawn = inliers;
  const t = current.telemetry || {};
  $('camera-caption').textContent = current.teaching
      ? `teaching: ${t.features} features, local map ${t.map_index}`
      : `local map ${t.map_index}: ${t.features} features, ${t.matches} matches, ${inliers} inliers`;
}

function drawHistogram(vote) {
  const canvas = $('histogram');
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  if (!vote || !vote.scores || vote.scores.length === 0) {
    page.histogram_bins = 0;
    page.winning_bin = -1;
    page.conclusive = vote ? vote.conclusive : null;
    $('histogram-caption').textContent = vote ? 'no score curve' : 'no alignment in this step';
    return;
  }
  const scores = vote.scores;
  const top = Math.max(...scores, 1e-9);
  const winner = Math.round((vote.shift_px - vote.origin_px) / vote.step_px);
  const w = canvas.width / scores.length;
  const h = canvas.height - 16;
  for (let i = 0; i < scores.length; i++) {
    ctx.fillStyle = i === winner ? (vote.conclusive ? COLOURS.inlier : COLOURS.outlier) : '#7a8ca0';
    const bar = (scores[i] / top) * h;
    ctx.fillRect(i * w, h - bar, Math.max(w - 0.5, 0.5), bar);
  }
  // Zero shift marked, so the offset of the peak reads at a glance.
  const zero = (-vote.origin_px / vote.step_px) * w;
  ctx.strokeStyle = '#000';
  ctx.beginPath(); ctx.moveTo(zero, 0); ctx.lineTo(zero, h); ctx.stroke();
  ctx.fillStyle = '#000';
  ctx.font = '11px sans-serif';
  ctx.fillText(`${vote.origin_px.toFixed(0)} px`, 2, canvas.height - 3);
  const end = vote.origin_px + vote.step_px * (scores.length - 1);
  ctx.fillText(`${end.toFixed(0)} px`, canvas.width - 50, canvas.height - 3);
  page.histogram_bins = scores.length;
  page.winning_bin = winner;
  page.conclusive = vote.conclusive;
  $('histogram-caption').textContent =
      `shift ${vote.shift_px.toFixed(1)} px, support ${vote.support}, ` +
      (vote.conclusive ? 'conclusive' : 'NOT conclusive: steering by the profile');
}

function drawPath(path) {
  const canvas = $('path');
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const lines = [
    [path.taught.ground_truth || [], COLOURS.taughtTruth, [4, 3]],
    [path.taught.odometry || [], COLOURS.taught, []],
    [path.travelled.ground_truth || [], COLOURS.truth, []],
    [path.travelled.odometry || [], COLOURS.travelled, []],
  ];
  const all = lines.flatMap(([points]) => points);
  page.path_taught_points = (path.taught.odometry || []).length;
  page.path_travelled_points = (path.travelled.odometry || []).length;
  if (all.length === 0) return;
  const xs = all.map((p) => p[0]);
  const ys = all.map((p) => p[1]);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const scale = Math.min((canvas.width - 20) / Math.max(x1 - x0, 1e-3),
                         (canvas.height - 20) / Math.max(y1 - y0, 1e-3));
  const px = (p) => [10 + (p[0] - x0) * scale, canvas.height - 10 - (p[1] - y0) * scale];
  for (const [points, colour, dash] of lines) {
    if (points.length === 0) continue;
    ctx.strokeStyle = colour;
    ctx.setLineDash(dash);
    ctx.lineWidth = 2;
    ctx.beginPath();
    points.forEach((p, i) => (i === 0 ? ctx.moveTo(...px(p)) : ctx.lineTo(...px(p))));
    ctx.stroke();
  }
  ctx.setLineDash([]);
  for (const [points, colour] of lines.slice(2)) {
    if (points.length === 0) continue;
    const [x, y] = px(points[points.length - 1]);
    ctx.fillStyle = colour;
    ctx.beginPath(); ctx.arc(x, y, 4, 0, 2 * Math.PI); ctx.fill();
  }
  ctx.fillStyle = '#000';
  ctx.font = '11px sans-serif';
  ctx.fillText(`1 m = ${scale.toFixed(0)} px`, 4, 12);
}

function drawPlot(id, series, colours) {
  const canvas = $(id);
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const values = series.flat().filter((v) => v !== null && Number.isFinite(v));
  ctx.fillStyle = '#000';
  ctx.font = '11px sans-serif';
  ctx.fillText(canvas.dataset.title, 4, 11);
  if (values.length === 0) return;
  let lo = Math.min(...values, 0);
  let hi = Math.max(...values, 0);
  if (hi - lo < 1e-9) hi = lo + 1;
  const y = (v) => canvas.height - 4 - ((v - lo) / (hi - lo)) * (canvas.height - 18);
  ctx.strokeStyle = '#ccc';
  ctx.beginPath(); ctx.moveTo(0, y(0)); ctx.lineTo(canvas.width, y(0)); ctx.stroke();
  series.forEach((line, k) => {
    const dx = canvas.width / Math.max(line.length - 1, 1);
    ctx.strokeStyle = colours[k];
    ctx.beginPath();
    let pen = false;
    line.forEach((v, i) => {
      if (v === null || !Number.isFinite(v)) { pen = false; return; }
      if (pen) ctx.lineTo(i * dx, y(v)); else ctx.moveTo(i * dx, y(v));
      pen = true;
    });
    ctx.stroke();
  });
  const last = series[0][series[0].length - 1];
  ctx.fillStyle = '#000';
  ctx.fillText(`${lo.toPrecision(3)} .. ${hi.toPrecision(3)}` +
               (last !== null && last !== undefined ? `, now ${Number(last).toPrecision(3)}` : ''),
               canvas.width - 190, 11);
}

function drawPlots(history) {
  drawPlot('plot-shift', [history.shift_px], ['#3060c0']);
  drawPlot('plot-correction', [history.correction], ['#a03080']);
  drawPlot('plot-features', [history.features, history.matches, history.votes],
           [COLOURS.feature, COLOURS.outlier, COLOURS.inlier]);
  drawPlot('plot-step', [history.step_ms], ['#555']);
}

function loadImage(url) {
  return new Promise((resolve) => {
    const image = new Image();
    image.onload = () => resolve(image);
    image.onerror = () => resolve(null);
    image.src = url;
  });
}

async function show(state) {
  if (state.replay && !replay) {
    replay = true;
    $('replay').hidden = false;
  }
  page.frame = state.frame;
  page.step = state.step;
  page.steps = state.steps;
  page.ended = state.ended;
  $('frame').textContent = state.frame;
  $('title').textContent = state.title;
  if (replay) {
    $('slider').max = Math.max(state.steps - 1, 0);
    if (wantedStep === null) $('slider').value = state.step;
    const t = state.current && state.current.telemetry;
    $('slider-label').textContent = `step ${state.step + 1} of ${state.steps}` +
                                    (t ? `, ${t.time.toFixed(2)} s` : '');
  }
  if (state.ended) setStatus(replay ? state.end_message : 'run ended: ' + state.end_message, 'ended');
  else setStatus('live', 'live');
  if (state.frame === shownFrame || !state.current) return;
  shownFrame = state.frame;
  const current = state.current;
  const image = current.image ? await loadImage('/api/image.jpg?frame=' + state.frame +
                                                 (replay ? '&step=' + state.step : '')) : null;
  drawCamera(current, image);
  drawHistogram(current.vote);
  drawPlots(state.history);
  const t = current.telemetry || {};
  page.last_shift = t.shift_px;
  page.last_features = t.features;
  page.updates += 1;
}

async function poll() {
  try {
    const state = await getJson('/api/state' + query());
    page.connected = true;
    await show(state);
    const now = Date.now();
    if (now - lastPath > PATH_MS || replay) {
      lastPath = now;
      drawPath(await getJson('/api/path' + query()));
    }
    if (playing && wantedStep !== null) {
      if (wantedStep + 1 >= state.steps) playing = false;
      else wantedStep += 1;
      $('slider').value = wantedStep;
    }
    publish();
    setTimeout(poll, POLL_MS);
  } catch (error) {
    // The server went away (run over, restarted): keep trying, the page recovers by itself.
    page.connected = false;
    publish();
    setStatus('connection lost, retrying', 'lost');
    setTimeout(poll, 1000);
  }
}

$('slider').addEventListener('input', () => { wantedStep = Number($('slider').value); });
$('play').addEventListener('click', () => {
  playing = !playing;
  $('play').textContent = playing ? 'pause' : 'play';
  if (wantedStep === null) wantedStep = 0;
});
poll();
