// The booth's page: the visitor view (camera, stages, drawing) and the operator view (#operator).
// State comes from the server as server-sent events; the page keeps only the visit id
// (localStorage) and the operator token (sessionStorage), so a reload restores everything.
"use strict";

const $ = (id) => document.getElementById(id);
const STAGE_FILES = { align: "face", contours: "contours", strokes: "strokes", plan: "plan" };

const page = {
  visitId: localStorage.getItem("booth.visit"),
  token: sessionStorage.getItem("booth.token"),
  photo: null,          // the Blob to send
  proposal: null,       // Promise of the server's answer to the photo proposed while the visitor looks at it
  stream: null,         // the camera
  visitorFeed: null,    // AbortController of the visitor's event stream
  operatorFeed: null,
  snapshot: null,
  plan: null,           // {width, height, strokes, ends_s} of page.planFor
  planFor: null,
  done: -1,             // strokes drawn at the last update, and when it came (performance.now())
  doneAt: 0,
  drawn: -1,            // strokes already on page.base (-1: a blank sheet is due)
  base: null,
};

// ------------------------------------------------------------------ server-sent events over fetch

// Reads `url` as an event stream, calling onData(json) per event; reconnects after a second.
// fetch (not EventSource) so that the operator's stream can carry the Authorization header.
function subscribe(url, headers, onData, onRefused) {
  const controller = new AbortController();
  (async () => {
    while (!controller.signal.aborted) {
      try {
        const response = await fetch(url, { headers, signal: controller.signal, cache: "no-store" });
        if (!response.ok) {
          const body = await response.json().catch(() => ({ error: response.statusText }));
          if (response.status === 401 || response.status === 403) { onRefused(body.error); return; }
          throw new Error(body.error);
        }
        const reader = response.body.getReader();
        const decoder = new TextDecoder();
        let buffer = "";
        for (;;) {
          const { value, done } = await reader.read();
          if (done) break;
          buffer += decoder.decode(value, { stream: true });
          let end;
          while ((end = buffer.indexOf("\n\n")) >= 0) {
            const event = buffer.slice(0, end);
            buffer = buffer.slice(end + 2);
            const data = event.split("\n").filter((l) => l.startsWith("data: ")).map((l) => l.slice(6)).join("\n");
            if (data) onData(JSON.parse(data));
          }
        }
      } catch (err) {
        if (controller.signal.aborted) return;
      }
      await new Promise((r) => setTimeout(r, 1000));
    }
  })();
  return controller;
}

function renderRobotPill(robot, several) {
  const pill = $("robot-pill");
  pill.dataset.state = robot.state;
  const who = robot.drawing ? ` · visitor ${robot.drawing}` : "";
  $("robot-text").textContent = `robot ${several ? `${robot.index} ` : ""}${robot.state}${who}`;
}

function fmtSeconds(s) {
  s = Math.max(0, Math.round(s));
  return s >= 60 ? `${Math.floor(s / 60)} min ${String(s % 60).padStart(2, "0")} s` : `${s} s`;
}

// ------------------------------------------------------------------ views

function route() {
  const hash = location.hash;
  if (hash.startsWith("#operator=")) {           // the link printed at start carries the token
    page.token = decodeURIComponent(hash.slice("#operator=".length));
    sessionStorage.setItem("booth.token", page.token);
    history.replaceState(null, "", "#operator");
  }
  const operator = location.hash === "#operator";
  $("visitor").hidden = operator;
  $("operator").hidden = !operator;
  if (operator) {
    stopCamera();
    startOperator();
  } else {
    if (page.operatorFeed) { page.operatorFeed.abort(); page.operatorFeed = null; }
    startVisitor();
  }
}

// ------------------------------------------------------------------ visitor: camera and review

function showScreen(name) {
  $("screen-camera").hidden = name !== "camera";
  $("screen-progress").hidden = name !== "progress";
}

async function startCamera() {
  if (page.stream) return;
  try {
    page.stream = await navigator.mediaDevices.getUserMedia({ video: { width: { ideal: 1280 }, height: { ideal: 960 } }, audio: false });
    $("video").srcObject = page.stream;
    $("no-camera").hidden = true;
    $("btn-take").hidden = false;
  } catch (err) {
    $("no-camera").hidden = false;
    $("btn-take").hidden = true;
  }
}

function stopCamera() {
  if (!page.stream) return;
  page.stream.getTracks().forEach((t) => t.stop());
  page.stream = null;
  $("video").srcObject = null;
}

function showLive() {
  dropProposal();
  page.photo = null;
  $("still").hidden = true;
  $("video").hidden = false;
  $("btn-take").hidden = !page.stream;
  $("btn-retake").hidden = true;
  $("btn-approve").hidden = true;
  $("upload-label").hidden = false;
  $("camera-title").textContent = "Smile! The robot will draw you.";
}

function showStill(blob) {
  page.photo = blob;
  const still = $("still");
  if (still.src) URL.revokeObjectURL(still.src);
  still.src = URL.createObjectURL(blob);
  still.hidden = false;
  $("video").hidden = true;
  $("btn-take").hidden = true;
  $("btn-retake").hidden = false;
  $("btn-approve").hidden = false;
  $("upload-label").hidden = true;
  $("camera-title").textContent = "Do you like it?";
  propose(blob);
}

// The photo is sent as soon as it is shown: the server computes the drawing while the visitor
// looks at it, and the approval only puts it in the line for a robot.
function propose(photo) {
  dropProposal();
  page.proposal = fetch("/api/visits?approved=false", { method: "POST", body: photo, headers: { "Content-Type": photo.type || "application/octet-stream" } })
    .then(async (response) => ({ ok: response.ok, body: await response.json().catch(() => ({ error: `the server answered ${response.status}` })) }))
    .catch(() => ({ ok: false, body: null }));
}

// A retake: the proposed photo is dropped on the server.
function dropProposal() {
  const proposal = page.proposal;
  page.proposal = null;
  if (proposal) proposal.then((answer) => { if (answer.ok) fetch(`/api/visits/${answer.body.id}`, { method: "DELETE" }).catch(() => {}); });
}

// The proposal's visit approved, or null (then the photo is sent again, approved, as before).
async function approveProposal() {
  const proposal = page.proposal;
  page.proposal = null;
  const answer = proposal ? await proposal : null;
  if (!answer || !answer.ok) return null;
  const response = await fetch(`/api/visits/${answer.body.id}/approve`, { method: "POST" });
  return response.ok ? answer.body : null;
}

async function countdownAndCapture() {
  const video = $("video");
  $("btn-take").hidden = true;
  $("upload-label").hidden = true;
  const countdown = $("countdown");
  countdown.hidden = false;
  for (const n of [3, 2, 1]) {
    countdown.textContent = n;
    await new Promise((r) => setTimeout(r, 1000));
  }
  countdown.hidden = true;
  const canvas = document.createElement("canvas");
  canvas.width = video.videoWidth;
  canvas.height = video.videoHeight;
  canvas.getContext("2d").drawImage(video, 0, 0);
  const flash = $("flash");
  flash.classList.add("on");
  requestAnimationFrame(() => requestAnimationFrame(() => flash.classList.remove("on")));
  const blob = await new Promise((r) => canvas.toBlob(r, "image/jpeg", 0.92));
  showStill(blob);
}

async function approve() {
  const photo = page.photo;
  if (!photo) return;
  $("btn-approve").disabled = true;
  try {
    let body = await approveProposal();
    if (!body) {  // no proposal, or the server lost it (a restart): the photo is sent approved
      const response = await fetch("/api/visits", { method: "POST", body: photo, headers: { "Content-Type": photo.type || "application/octet-stream" } });
      body = await response.json().catch(() => ({ error: `the server answered ${response.status}` }));
      if (!response.ok) { showMessage(upperFirst(body.error)); return; }
    }
    page.visitId = body.id;
    localStorage.setItem("booth.visit", body.id);
    stopCamera();
    followVisit();
  } catch (err) {
    showMessage("The booth's server cannot be reached. Please ask the operator.");
  } finally {
    $("btn-approve").disabled = false;
  }
}

function upperFirst(text) {
  text = String(text || "Something went wrong.");
  return text.charAt(0).toUpperCase() + text.slice(1) + (/[.!?]$/.test(text) ? "" : ".");
}

function showMessage(text) {
  $("message-text").textContent = text;
  $("message").hidden = false;
}

function newVisitor() {
  if (page.visitorFeed) { page.visitorFeed.abort(); page.visitorFeed = null; }
  page.visitId = null;
  localStorage.removeItem("booth.visit");
  page.plan = page.planFor = null;
  page.done = -1;
  page.drawn = -1;
  $("message").hidden = true;
  document.querySelectorAll("#stages li").forEach((li) => { li.classList.remove("done"); li.querySelector("img").removeAttribute("src"); });
  showScreen("camera");
  showLive();
  startCamera();
  page.visitorFeed = subscribe("/api/events", {}, renderVisitor, () => {});
}

function startVisitor() {
  if (page.visitId) followVisit();
  else newVisitor();
}

function followVisit() {
  if (page.visitorFeed) page.visitorFeed.abort();
  showScreen("progress");
  page.visitorFeed = subscribe(`/api/events?visit=${encodeURIComponent(page.visitId)}`, {}, renderVisitor, () => {});
}

// ------------------------------------------------------------------ visitor: stages and drawing

function renderVisitor(snap) {
  page.snapshot = snap;
  renderRobotPill(snap.robot, (snap.robots || []).length > 1);
  if (!page.visitId) return;
  const v = snap.visit;
  if (!v) { newVisitor(); return; }            // the server does not know this visit (restarted)
  const title = $("status-title"), sub = $("status-sub");
  $("btn-new").hidden = !["done", "stopped"].includes(v.state);
  if (v.state === "failed") {
    showMessage(v.message);
    return;
  }
  const others = v.ahead === 1 ? "1 visitor is" : `${v.ahead} visitors are`;
  const texts = {
    computing: ["Making your portrait…", `Visitor ${v.number}`],
    waiting: v.ahead > 0 ? ["Your portrait is ready!", `${others} before you at the robot`]
      : snap.robot.needs_start ? ["Your portrait is ready!", "The robot starts as soon as the operator says go"]
      : ["Your portrait is ready!", "The robot is about to start"],
    drawing: ["The robot is drawing you", (snap.robots || []).length > 1 ? `Visitor ${v.number} · robot ${v.robot}` : `Visitor ${v.number}`],
    paused: ["The robot is taking a short break", "It will go on in a moment"],
    stopped: ["The drawing was stopped", "Please ask the operator"],
    done: ["Done! Here is your drawing", `Visitor ${v.number} · thank you for visiting`],
  }[v.state];
  title.textContent = texts[0];
  sub.textContent = texts[1];
  document.querySelectorAll("#stages li").forEach((li) => {
    const done = v.stages.includes(li.dataset.stage);
    const img = li.querySelector("img");
    if (done && !img.getAttribute("src")) img.src = `/api/visits/${v.id}/files/${li.dataset.file}`;
    li.classList.toggle("done", done);
  });
  if (v.strokes_done !== page.done) { page.done = v.strokes_done; page.doneAt = performance.now(); }
  if (v.strokes_total > 0 && page.planFor !== v.id) loadPlan(v.id);
}

async function loadPlan(visitId) {
  page.planFor = visitId;
  try {
    const response = await fetch(`/api/visits/${visitId}/plan`, { cache: "no-store" });
    if (!response.ok) throw new Error(String(response.status));
    const plan = await response.json();
    plan.scale = 900 / Math.max(plan.width, plan.height);
    const canvas = $("canvas");
    canvas.width = Math.round(plan.width * plan.scale);
    canvas.height = Math.round(plan.height * plan.scale);
    page.base = document.createElement("canvas");   // the finished strokes
    page.base.width = canvas.width;
    page.base.height = canvas.height;
    page.plan = plan;
    page.drawn = -1;
  } catch (err) {
    page.planFor = null;
  }
}

function strokePath(ctx, points, upTo) {   // upTo: how much of the stroke, 0..1; returns the pen's position
  const n = points.length, s = page.plan.scale;
  if (n === 0) return null;
  ctx.beginPath();
  ctx.moveTo(points[0][0] * s, points[0][1] * s);
  if (n === 1) { ctx.lineTo(points[0][0] * s + 0.5, points[0][1] * s); ctx.stroke(); return points[0]; }
  const last = upTo * (n - 1), whole = Math.floor(last);
  for (let i = 1; i <= whole; i++) ctx.lineTo(points[i][0] * s, points[i][1] * s);
  let tip = points[whole];
  if (whole < n - 1) {
    const f = last - whole, a = points[whole], b = points[whole + 1];
    tip = [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f];
    ctx.lineTo(tip[0] * s, tip[1] * s);
  }
  ctx.stroke();
  return tip;
}

function setInk(ctx) {
  ctx.strokeStyle = "#1b1d26";
  ctx.lineWidth = Math.max(2, 1.1 * page.plan.scale);
  ctx.lineCap = "round";
  ctx.lineJoin = "round";
}

// Each frame: the finished strokes (kept on page.base), then the stroke in progress as far as the
// estimated time since its start says, with the pen's tip.
function animate() {
  requestAnimationFrame(animate);
  const plan = page.plan, v = page.snapshot && page.snapshot.visit;
  if (!plan || !v || page.planFor !== v.id || $("screen-progress").hidden) return;
  const total = plan.strokes.length;
  const done = v.state === "done" ? total : Math.min(v.strokes_done, total);
  const moving = v.state === "drawing" && done < total;
  const ends = plan.ends_s, totalS = ends.length ? ends[ends.length - 1] : 0;
  const start = done > 0 ? ends[done - 1] : 0;
  const span = moving ? Math.max(ends[done] - start, 1e-3) : 0;
  const fraction = moving ? Math.min(1, (performance.now() - page.doneAt) / 1000 / span) : 0;
  const elapsed = start + fraction * span;
  if (done !== page.drawn || moving) {
    const base = page.base.getContext("2d");
    if (done < page.drawn || page.drawn < 0) {  // a fresh sheet, with the whole drawing faintly pencilled in
      base.fillStyle = "#fdfbf5";
      base.fillRect(0, 0, page.base.width, page.base.height);
      setInk(base);
      base.strokeStyle = "#e6e1d3";
      for (const points of plan.strokes) strokePath(base, points, 1);
      page.drawn = 0;
    }
    setInk(base);
    for (let k = page.drawn; k < done; k++) strokePath(base, plan.strokes[k], 1);
    page.drawn = done;
    const ctx = $("canvas").getContext("2d");
    ctx.drawImage(page.base, 0, 0);
    if (moving) {
      setInk(ctx);
      const tip = strokePath(ctx, plan.strokes[done], fraction);
      if (tip) {
        ctx.fillStyle = "#ffb347";
        ctx.beginPath();
        ctx.arc(tip[0] * plan.scale, tip[1] * plan.scale, 8, 0, 2 * Math.PI);
        ctx.fill();
      }
    }
  }
  const shown = v.state === "done" ? 1 : totalS > 0 ? elapsed / totalS : done / Math.max(total, 1);
  $("meter").style.width = `${(100 * shown).toFixed(1)}%`;
  $("progress-text").textContent = v.state === "done" ? `${total} strokes, drawn in about ${fmtSeconds(totalS)}`
    : ["drawing", "paused", "stopped"].includes(v.state) ? `${done} of ${total} strokes · about ${fmtSeconds(totalS - elapsed)} left`
    : `${total} strokes · about ${fmtSeconds(totalS)} of drawing`;
}

// ------------------------------------------------------------------ operator

function operatorHeaders() { return { Authorization: `Bearer ${page.token}` }; }

function startOperator() {
  if (page.visitorFeed) { page.visitorFeed.abort(); page.visitorFeed = null; }
  if (!page.token) { showTokenForm(""); return; }
  $("token-form").hidden = true;
  $("op-panel").hidden = false;
  if (page.operatorFeed) page.operatorFeed.abort();
  page.operatorFeed = subscribe("/api/operator/events", operatorHeaders(), renderOperator, (error) => {
    page.token = null;
    sessionStorage.removeItem("booth.token");
    showTokenForm(upperFirst(error));
  });
}

function showTokenForm(error) {
  $("token-form").hidden = false;
  $("op-panel").hidden = true;
  $("token-error").textContent = error;
}

async function operatorAction(action, robot) {
  const error = $(`op-robot-${robot}`).querySelector(".robot-error");
  error.textContent = "";
  try {
    const response = await fetch(`/api/operator/${action}?robot=${robot}`, { method: "POST", headers: operatorHeaders() });
    if (!response.ok) {
      const body = await response.json().catch(() => ({ error: response.statusText }));
      error.textContent = upperFirst(body.error);
    }
  } catch (err) {
    error.textContent = "The booth's server cannot be reached.";
  }
}

// One panel per robot, made from #robot-template the first time the booth's robots are known.
function robotPanels(count) {
  const box = $("op-robots");
  if (box.children.length === count) return box.children;
  box.replaceChildren();
  for (let i = 0; i < count; i++) {
    const panel = $("robot-template").content.firstElementChild.cloneNode(true);
    panel.id = `op-robot-${i}`;
    panel.dataset.robot = String(i);
    panel.querySelectorAll("button").forEach((b) => b.addEventListener("click", () => operatorAction(b.dataset.action, i)));
    box.appendChild(panel);
  }
  box.classList.toggle("several", count > 1);
  return box.children;
}

function renderRobotPanel(panel, robot, snap, title) {
  const state = robot.state;
  panel.dataset.state = state;
  panel.querySelector(".robot-title").textContent = title;
  panel.querySelector(".robot-state").textContent = state;
  const current = snap.visits.find((v) => v.number === robot.drawing);
  panel.querySelector(".robot-current").textContent = current ? `Visitor ${current.number}: ${progressText(current)}` : "\u00a0";
  const fraction = current && current.strokes_total ? current.strokes_done / current.strokes_total : 0;
  panel.querySelector(".meter-fill").style.width = `${(100 * fraction).toFixed(1)}%`;
  panel.querySelector(".robot-fault").textContent = robot.fault || "";
  const waiting = snap.visits.some((v) => v.state === "waiting");
  const button = (action) => panel.querySelector(`[data-action="${action}"]`);
  button("start").disabled = !(["idle", "ready", "paused", "stopped"].includes(state) && (waiting || state === "paused" || state === "stopped"));
  button("pause").disabled = state !== "drawing";
  button("resume").disabled = !["pausing", "paused", "stopped"].includes(state);
  button("stop").disabled = !["drawing", "pausing", "paused"].includes(state);
}

function cell(row, text) { const td = document.createElement("td"); td.textContent = text; row.appendChild(td); return td; }

function progressText(v) {
  if (v.state === "computing") return `${v.stages.length} of 4 stages`;
  if (v.strokes_total === 0) return "";
  return `${v.strokes_done} / ${v.strokes_total} strokes · ${fmtSeconds(v.remaining_s)} left`;
}

function renderOperator(snap) {
  renderRobotPill(snap.robot, (snap.robots || []).length > 1);
  const panels = robotPanels(snap.robots.length);
  snap.robots.forEach((robot, i) => {
    const title = snap.robots.length > 1 ? `Robot ${i} · ${robot.robot}` : "Robot";
    renderRobotPanel(panels[i], robot, snap, title);
  });

  $("op-queue").parentElement.hidden = snap.visits.length === 0;
  const tbody = $("op-queue");
  tbody.replaceChildren();
  for (const v of snap.visits) {
    const row = document.createElement("tr");
    row.dataset.state = v.state;
    cell(row, `#${v.number}`);
    cell(row, v.state);
    cell(row, progressText(v));
    tbody.appendChild(row);
  }
  $("op-queue-empty").hidden = snap.visits.length > 0;

  const stopped = $("op-stopped");
  stopped.replaceChildren();
  if (snap.stopped.length) {
    const h = document.createElement("h3");
    h.textContent = "Stopped or failed";
    stopped.appendChild(h);
  }
  for (const v of snap.stopped.slice(0, 6)) {
    const p = document.createElement("p");
    p.className = "stopped-item";
    p.append(`#${v.number} ${v.state}: ${v.message} `);
    if (v.state === "stopped") {
      const code = document.createElement("code");
      code.textContent = `robocodraw resume RUNS/${v.id}`;
      p.append("(", code, ")");
    }
    stopped.appendChild(p);
  }

  const gallery = $("op-gallery");
  const ids = snap.gallery.map((v) => v.id).join(",");
  if (gallery.dataset.ids !== ids) {
    gallery.dataset.ids = ids;
    gallery.replaceChildren();
    for (const v of snap.gallery) {
      const card = document.createElement("div");
      card.className = "card";
      card.dataset.visit = v.id;
      const img = document.createElement("img");
      img.src = `/api/visits/${v.id}/files/png`;
      img.alt = `drawing of visitor ${v.number}`;
      const title = document.createElement("div");
      title.className = "title";
      title.textContent = `Visitor ${v.number}`;
      const links = document.createElement("div");
      links.className = "links";
      for (const [label, name] of [["PNG", "png"], ["SVG", "svg"], ["G-code", "gcode"]]) {
        const a = document.createElement("a");
        a.href = `/api/visits/${v.id}/files/${name}`;
        a.textContent = label;
        a.setAttribute("download", "");
        a.dataset.kind = name;
        links.appendChild(a);
      }
      card.append(img, title, links);
      gallery.appendChild(card);
    }
  }
  $("op-gallery-empty").hidden = snap.gallery.length > 0;
}

// ------------------------------------------------------------------ wiring

document.addEventListener("DOMContentLoaded", () => {
  $("btn-take").addEventListener("click", countdownAndCapture);
  $("btn-retake").addEventListener("click", showLive);
  $("btn-approve").addEventListener("click", approve);
  $("btn-again").addEventListener("click", newVisitor);
  $("btn-new").addEventListener("click", newVisitor);
  $("file").addEventListener("change", (event) => {
    const file = event.target.files[0];
    event.target.value = "";
    if (file) showStill(file);
  });
  $("token-form").addEventListener("submit", (event) => {
    event.preventDefault();
    page.token = $("token").value.trim();
    sessionStorage.setItem("booth.token", page.token);
    $("token").value = "";
    startOperator();
  });
  window.addEventListener("hashchange", route);
  route();
  requestAnimationFrame(animate);
});
