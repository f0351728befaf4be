"""The page's script: a canvas viewer of a run, written for this page (no library), inlined by :mod:`.page`.

It reads the run from the page's ``<script type="application/json"
id="run-data">`` (:func:`robot.episode.render.page.write_page` writes it) and
draws every frame as :mod:`robot.episode.render.scene` does: the terrain's
faces, then the robot's boxes from each body's position and quaternion, lit
from one direction and painted far to near, the camera following the
pelvis. Drag to orbit, the wheel to zoom, space or the button to play and
pause, the slider to pick a time. ``window.viewer`` (``draw(frame)``,
``frameCount``) lets a test drive it.
"""

VIEWER_JS = r"""
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("run-data").textContent);
  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");
  const slider = document.getElementById("time");
  const button = document.getElementById("play");
  const frameCount = data.time.length;
  const bodyCount = data.bodies.length;

  function floats(base64) {  // little-endian float32, as the page stores them
    const bytes = atob(base64);
    const view = new DataView(new ArrayBuffer(bytes.length));
    for (let i = 0; i < bytes.length; i++) view.setUint8(i, bytes.charCodeAt(i));
    const out = new Float32Array(bytes.length / 4);
    for (let i = 0; i < out.length; i++) out[i] = view.getFloat32(4 * i, true);
    return out;
  }
  const position = floats(data.position);
  const quaternion = floats(data.quaternion);
  const camera = Object.assign({}, data.camera);
  let frame = 0, playing = true, clock = data.time[0], last = null, drag = null;

  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const unit = (a) => { const n = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / n, a[1] / n, a[2] / n]; };

  function rotate(f, b, v) {  // body b's quaternion (x, y, z, w) at frame f applied to v
    const k = 4 * (f * bodyCount + b);
    const q = [quaternion[k], quaternion[k + 1], quaternion[k + 2]], w = quaternion[k + 3];
    const t = cross(q, v).map((x) => 2 * x);
    const u = cross(q, t);
    return [v[0] + w * t[0] + u[0], v[1] + w * t[1] + u[1], v[2] + w * t[2] + u[2]];
  }

  function view(target) {
    const az = camera.azimuth * Math.PI / 180, el = camera.elevation * Math.PI / 180;
    const back = [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)];
    const forward = back.map((x) => -x);
    const right = unit(cross(forward, [0, 0, 1]));
    const eye = [0, 1, 2].map((i) => target[i] + camera.distance * back[i]);
    return {target, eye, right, up: cross(right, forward), forward, focal: data.focalRatio * canvas.height};
  }

  function project(v, p) {
    const d = sub(p, v.eye), depth = dot(d, v.forward), scale = v.focal / Math.max(depth, 1e-6);
    return [canvas.width / 2 + dot(d, v.right) * scale, canvas.height / 2 - dot(d, v.up) * scale, depth];
  }

  function robotFaces(f) {
    const faces = [];
    for (let b = 0; b < bodyCount; b++) {
      const origin = [0, 1, 2].map((i) => position[3 * (f * bodyCount + b) + i]);
      const size = data.boxSize[b], offset = data.boxOffset[b];
      const centre = rotate(f, b, offset).map((x, i) => x + origin[i]);
      const corners = [];
      for (let c = 0; c < 8; c++) {
        const local = [0, 1, 2].map((i) => offset[i] + (((c >> (2 - i)) & 1) - 0.5) * size[i]);
        corners.push(rotate(f, b, local).map((x, i) => x + origin[i]));
      }
      for (const face of data.boxFaces) {
        const points = face.map((c) => corners[c]);
        const middle = [0, 1, 2].map((i) => points.reduce((s, p) => s + p[i], 0) / points.length);
        faces.push({points, middle, normal: unit(sub(middle, centre)), colour: data.bodyColours[b]});
      }
    }
    return faces;
  }

  function terrainFaces(layer) {
    const vertices = floats(layer.vertices), faces = [];
    for (let i = 0; i + 1 < layer.starts.length; i++) {
      const points = [];
      for (let k = layer.starts[i]; k < layer.starts[i + 1]; k++) {
        points.push([vertices[3 * k], vertices[3 * k + 1], vertices[3 * k + 2]]);
      }
      const middle = [0, 1, 2].map((j) => points.reduce((s, p) => s + p[j], 0) / points.length);
      faces.push({points, middle, normal: layer.normals[i], colour: layer.colours[i]});
    }
    return faces;
  }
  const terrain = data.terrain.map(terrainFaces);  // layers: the ground, then what lies on it

  function paint(faces, v) {  // the faces that face the eye, far to near, lit
    const shown = [];
    for (const face of faces) {
      if (Math.abs(face.middle[0] - v.target[0]) >= data.viewHalfLength) continue;
      if (dot(face.normal, sub(v.eye, face.middle)) <= 0) continue;
      const projected = face.points.map((p) => project(v, p));
      if (Math.min(...projected.map((p) => p[2])) <= 0.05) continue;
      const depth = projected.reduce((s, p) => s + p[2], 0) / projected.length;
      shown.push({projected, depth, face});
    }
    shown.sort((a, b) => b.depth - a.depth);
    for (const {projected, face} of shown) {
      const light = 0.45 + 0.55 * Math.min(1, Math.max(0, dot(face.normal, data.light)));
      const rgb = face.colour.map((c) => Math.round(255 * c * light));
      ctx.beginPath();
      ctx.moveTo(projected[0][0], projected[0][1]);
      for (const p of projected.slice(1)) ctx.lineTo(p[0], p[1]);
      ctx.closePath();
      ctx.fillStyle = "rgb(" + rgb.join(",") + ")";
      ctx.strokeStyle = "rgb(" + rgb.map((c) => Math.round(0.8 * c)).join(",") + ")";
      ctx.lineWidth = 0.5;
      ctx.fill();
      ctx.stroke();
    }
    return shown.length;
  }

  function draw(f) {
    frame = f;
    const pelvis = 3 * (f * bodyCount + data.pelvis);
    const v = view([position[pelvis], 0, data.targetHeight]);
    ctx.fillStyle = data.sky;
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    const painted = terrain.reduce((n, layer) => n + paint(layer, v), 0) + paint(robotFaces(f), v);
    const size = Math.max(10, Math.round(canvas.height / 32));
    ctx.fillStyle = "rgb(20,20,20)";
    ctx.font = "bold " + size + "px sans-serif";
    ctx.fillText(data.title, 8, 8 + size);
    ctx.font = size + "px monospace";
    data.captions[f].forEach((line, i) => ctx.fillText(line, 8, 8 + (i + 2.2) * size * 1.25));
    slider.value = String(f);
    return painted;
  }

  function tick(now) {
    if (playing && last !== null) {
      clock += (now - last) / 1000;
      if (clock > data.time[frameCount - 1]) clock = data.time[0];
      let f = frame > 0 && data.time[frame] <= clock ? frame : 0;
      while (f + 1 < frameCount && data.time[f + 1] <= clock) f++;
      if (f !== frame) draw(f);
    }
    last = now;
    requestAnimationFrame(tick);
  }

  function setPlaying(on) {
    playing = on;
    button.textContent = on ? "pause" : "play";
    clock = data.time[frame];
  }

  slider.max = String(frameCount - 1);
  slider.addEventListener("input", () => { setPlaying(false); draw(Number(slider.value)); });
  button.addEventListener("click", () => setPlaying(!playing));
  window.addEventListener("keydown", (event) => {
    if (event.key === " ") { event.preventDefault(); setPlaying(!playing); }
  });
  canvas.addEventListener("pointerdown", (event) => { drag = [event.clientX, event.clientY]; });
  window.addEventListener("pointerup", () => { drag = null; });
  window.addEventListener("pointermove", (event) => {
    if (drag === null) return;
    camera.azimuth -= 0.4 * (event.clientX - drag[0]);
    camera.elevation = Math.min(85, Math.max(-5, camera.elevation + 0.3 * (event.clientY - drag[1])));
    drag = [event.clientX, event.clientY];
    draw(frame);
  });
  canvas.addEventListener("wheel", (event) => {
    event.preventDefault();
    camera.distance = Math.min(8, Math.max(0.5, camera.distance * Math.exp(0.001 * event.deltaY)));
    draw(frame);
  });
  window.viewer = {draw, frameCount};
  draw(0);
  requestAnimationFrame(tick);
})();
"""
