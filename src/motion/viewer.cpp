#include "crbm/motion/viewer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "crbm/error.hpp"
#include "crbm/files.hpp"
#include "crbm/motion/features.hpp"
#include "crbm/motion/kinematics.hpp"

namespace crbm {
namespace {

// The page. __TITLE__ and __DATA__ are replaced; the data is JSON inside a script element.
const char* const kPage = R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>__TITLE__</title>
<style>
 body{margin:0;background:#15181d;color:#dde;font:13px sans-serif;overflow:hidden}
 #bar{position:fixed;top:0;left:0;right:0;padding:6px 10px;background:#22262e;display:flex;gap:10px;align-items:center}
 #bar input[type=range]{flex:1}
 #view{display:block}
 #timeline{position:fixed;bottom:0;left:0;background:#1c2027}
 #legend{position:fixed;bottom:64px;left:10px}
 .sw{display:inline-block;width:10px;height:10px;margin:0 4px 0 10px;border-radius:2px}
 button,select{background:#333a45;color:#dde;border:1px solid #556;border-radius:3px;padding:2px 8px}
</style></head><body>
<div id="bar"><b>__TITLE__</b><button id="play">Pause</button>
<input id="slider" type="range" min="0" value="0" step="1">
<span>frame <span id="frame">0</span> / <span id="total">0</span></span>
<label>speed <select id="speed"><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option></select></label>
<label><input id="inplace" type="checkbox" checked> in place</label>
<span id="hint">drag: orbit, wheel: zoom</span></div>
<canvas id="view"></canvas><div id="legend"></div><canvas id="timeline"></canvas>
<script id="data" type="application/json">__DATA__</script>
<script>
"use strict";
const D = JSON.parse(document.getElementById("data").textContent);
const clips = D.clips, view = document.getElementById("view"), tl = document.getElementById("timeline");
const ctx = view.getContext("2d"), tctx = tl.getContext("2d");
const slider = document.getElementById("slider"), frameOut = document.getElementById("frame");
const palette = ["#e6194b","#3cb44b","#ffe119","#4363d8","#f58231","#911eb4","#46f0f0","#f032e6","#bcf60c","#fabebe","#008080","#e6beff"];
let frames = 0, extent = 1;
for (const c of clips) {
  frames = Math.max(frames, c.frames);
  let lo = [1e30,1e30,1e30], hi = [-1e30,-1e30,-1e30];
  for (let j = 0; j < c.parents.length; ++j) for (let k = 0; k < 3; ++k) {
    if (!c.inbody[j]) continue;  // the figure's size, not its distance from a motionless root
    const v = c.pos[j*3+k]; lo[k] = Math.min(lo[k], v); hi[k] = Math.max(hi[k], v);
  }
  extent = Math.max(extent, hi[0]-lo[0], hi[1]-lo[1], hi[2]-lo[2]);
}
slider.max = Math.max(0, frames - 1);
document.getElementById("total").textContent = frames;
let yaw = 0.3, pitch = 0.3, dist = 1.6 + 0.62 * clips.length, playing = true, t = 0, last = performance.now();
const spacing = extent * 1.2;
function clipFrame(c, f) { return Math.min(f, c.frames - 1); }
// The body root: the first joint whose translation moves (Hips below a motionless joint_Root).
function root(c, f) { const o = (clipFrame(c, f) * c.parents.length + c.body) * 3; return [c.pos[o], c.pos[o+1], c.pos[o+2]]; }
function project(p, target, w, h) {
  const x = p[0]-target[0], y = p[1]-target[1], z = p[2]-target[2];
  const cy = Math.cos(yaw), sy = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
  const x1 = cy*x - sy*z, z1 = sy*x + cy*z;
  const y2 = cp*y - sp*z1, z2 = sp*y + cp*z1;
  const depth = dist*extent + z2, f = Math.min(w, h) * 0.9 / Math.max(depth, 1e-6) * extent;
  return [w/2 + x1*f/extent, h/2 - y2*f/extent, depth];
}
function draw() {
  const w = view.width, h = view.height, f = Math.round(t);
  ctx.fillStyle = "#15181d"; ctx.fillRect(0, 0, w, h);
  // Clips side by side along X; "in place" keeps each walker over its own spot (its root's
  // ground position subtracted), otherwise they follow their world trajectories.
  const inPlace = document.getElementById("inplace").checked;
  const shift = clips.map((c, i) => { const r = root(c, f); return inPlace ? [i*spacing - r[0], -r[2]] : [i*spacing, 0]; });
  let target = [0, 0, 0];
  clips.forEach((c, i) => { const r = root(c, f); target[0] += r[0] + shift[i][0]; target[1] += r[1]*0.8; target[2] += r[2] + shift[i][1]; });
  target = target.map(v => v / Math.max(1, clips.length));
  const ground = clips.length ? clips[0].ground : 0;
  ctx.strokeStyle = "#2c323c"; ctx.lineWidth = 1;
  const step = extent / 4, n = 12, gx = Math.round(target[0]/step)*step, gz = Math.round(target[2]/step)*step;
  for (let i = -n; i <= n; ++i) {
    let a = project([gx+i*step, ground, gz-n*step], target, w, h), b = project([gx+i*step, ground, gz+n*step], target, w, h);
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
    a = project([gx-n*step, ground, gz+i*step], target, w, h); b = project([gx+n*step, ground, gz+i*step], target, w, h);
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
  }
  clips.forEach((c, i) => {
    const o = clipFrame(c, f) * c.parents.length * 3, pts = [];
    for (let j = 0; j < c.parents.length; ++j) pts.push(project([c.pos[o+j*3] + shift[i][0], c.pos[o+j*3+1], c.pos[o+j*3+2] + shift[i][1]], target, w, h));
    ctx.strokeStyle = palette[i % palette.length]; ctx.lineWidth = 3; ctx.lineCap = "round";
    for (let j = 0; j < c.parents.length; ++j) {
      const p = c.parents[j]; if (p < 0) continue;
      // A bone from a joint outside the body (the Bandai joint_Root, motionless at the origin,
      // whose rest offset to Hips is already 437 cm) is drawn only while the body is near it.
      const a = o + p*3, b = o + j*3;
      const len = Math.hypot(c.pos[a]-c.pos[b], c.pos[a+1]-c.pos[b+1], c.pos[a+2]-c.pos[b+2]);
      if (!c.inbody[p] && len > 0.25 * c.size) continue;   // a joint outside the body: only when near it
      if (len > 1.5 * c.rest[j] + 0.1 * c.size) continue;   // any bone stretched by translation
      ctx.beginPath(); ctx.moveTo(pts[p][0], pts[p][1]); ctx.lineTo(pts[j][0], pts[j][1]); ctx.stroke();
    }
    ctx.fillStyle = "#dde";
    for (let j = 0; j < pts.length; ++j) if (c.inbody[j]) { const q = pts[j]; ctx.beginPath(); ctx.arc(q[0], q[1], 2.5, 0, 6.3); ctx.fill(); }
    // The label above the moving body (the body root and the joints below it).
    let top = pts[c.body]; for (let j = 0; j < pts.length; ++j) if (c.inbody[j] && pts[j][1] < top[1]) top = pts[j];
    ctx.fillText(c.name, top[0] - 20, top[1] - 12);
  });
  // Timeline: each clip's style weights per frame as stacked colours; the cursor is the frame.
  const tw = tl.width, th = tl.height, rows = Math.max(1, clips.length), rh = th / rows;
  tctx.fillStyle = "#1c2027"; tctx.fillRect(0, 0, tw, th);
  clips.forEach((c, i) => {
    const L = c.styles.length; if (!L || !c.labels.length) return;
    for (let x = 0; x < tw; ++x) {
      const g = Math.min(c.frames - 1, Math.floor(x / tw * frames)); let y = i * rh;
      for (let s = 0; s < L; ++s) {
        const wgt = Math.max(0, c.labels[g*L + s]); if (wgt <= 0) continue;
        tctx.fillStyle = palette[s % palette.length]; tctx.fillRect(x, y, 1, wgt * rh); y += wgt * rh;
      }
    }
  });
  tctx.fillStyle = "#fff"; tctx.fillRect(Math.floor(f / Math.max(1, frames) * tw), 0, 2, th);
  slider.value = f; frameOut.textContent = f;
}
function resize() {
  view.width = window.innerWidth; view.height = Math.max(100, window.innerHeight - 100);
  tl.width = window.innerWidth; tl.height = 28 + 8 * Math.min(clips.length, 4);
  draw();
}
function tick() {
  const now = performance.now(), dt = Math.min(0.25, (now - last) / 1000); last = now;
  if (playing && frames > 1) {
    t += dt * (clips.length ? clips[0].fps : 30) * parseFloat(document.getElementById("speed").value);
    if (t >= frames) t = 0;
    draw();
  }
}
document.getElementById("inplace").onchange = draw;
document.getElementById("play").onclick = e => { playing = !playing; e.target.textContent = playing ? "Pause" : "Play"; };
slider.oninput = () => { t = parseInt(slider.value, 10); draw(); };
let drag = null;
view.onmousedown = e => { drag = [e.clientX, e.clientY]; };
window.onmouseup = () => { drag = null; };
window.onmousemove = e => {
  if (!drag) return;
  yaw += (e.clientX - drag[0]) * 0.01; pitch = Math.max(-1.4, Math.min(1.4, pitch + (e.clientY - drag[1]) * 0.01));
  drag = [e.clientX, e.clientY]; draw();
};
view.onwheel = e => { e.preventDefault(); dist = Math.max(0.5, Math.min(20, dist * (e.deltaY > 0 ? 1.1 : 0.9))); draw(); };
window.onresize = resize;
const legend = document.getElementById("legend");
const names = clips.length ? clips[0].styles : [];
legend.innerHTML = names.map((s, i) => '<span class="sw" style="background:' + palette[i % palette.length] + '"></span>' + s).join("");
resize();
// For tests: whether the picture has more than a few colours.
try {
  const px = ctx.getImageData(0, 0, view.width, view.height).data, seen = new Set();
  for (let i = 0; i < px.length && seen.size < 50; i += 4 * 97) seen.add(px[i] << 16 | px[i+1] << 8 | px[i+2]);
  document.body.dataset.colours = seen.size;
} catch (e) { document.body.dataset.colours = -1; }
setInterval(tick, 16);
</script></body></html>
)HTML";

void append_number(std::string& out, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.5g", v);
  out += buf;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '<') {
      out += "\\u003c";  // never "</script>" inside the page
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

std::string viewer_html(const std::vector<ViewerClip>& clips, const std::string& title) {
  std::string data = "{\"clips\": [";
  for (std::size_t i = 0; i < clips.size(); ++i) {
    const ViewerClip& c = clips[i];
    const auto& js = c.motion.skeleton.joints;
    const auto pos = world_positions(c.motion);
    double ground = 1e300;
    for (std::size_t k = 1; k < pos.size(); k += 3) ground = std::min(ground, pos[k]);
    if (pos.empty()) ground = 0;
    data += (i ? ", " : "") + std::string("{\"name\": ") + json_string(c.name) + ", \"fps\": ";
    append_number(data, c.motion.fps());
    data += ", \"frames\": " + std::to_string(c.motion.frames) + ", \"ground\": ";
    append_number(data, ground);
    // The body root, the joints of the body (it and below it), each bone's rest length and the
    // body's size in the first frame: what the page needs to follow the walker and to leave out
    // a bone stretched by translation channels.
    const int body = c.motion.frames > 0 ? FeaturePipeline::choose_body_root(c.motion) : 0;
    std::vector<bool> in_body(js.size(), false);
    for (std::size_t j = 0; j < js.size(); ++j) {
      in_body[j] = static_cast<int>(j) == body ||
                   (js[j].parent >= 0 && in_body[static_cast<std::size_t>(js[j].parent)]);
    }
    double size = 0;
    if (c.motion.frames > 0) {
      for (int k = 0; k < 3; ++k) {
        double lo = 1e300, hi = -1e300;
        for (std::size_t j = 0; j < js.size(); ++j) {
          if (!in_body[j]) continue;
          lo = std::min(lo, pos[j * 3 + static_cast<std::size_t>(k)]);
          hi = std::max(hi, pos[j * 3 + static_cast<std::size_t>(k)]);
        }
        size = std::max(size, hi - lo);
      }
    }
    data += ", \"body\": " + std::to_string(body) + ", \"size\": ";
    append_number(data, size);
    data += ", \"inbody\": [";
    for (std::size_t j = 0; j < js.size(); ++j)
      data += (j ? "," : "") + std::string(in_body[j] ? "1" : "0");
    data += "], \"rest\": [";
    for (std::size_t j = 0; j < js.size(); ++j) {
      if (j) data += ',';
      append_number(data, std::hypot(js[j].offset[0], js[j].offset[1], js[j].offset[2]));
    }
    data += "], \"parents\": [";
    for (std::size_t j = 0; j < js.size(); ++j)
      data += (j ? "," : "") + std::to_string(js[j].parent);
    data += "], \"styles\": [";
    for (std::size_t s = 0; s < c.styles.size(); ++s)
      data += (s ? "," : "") + json_string(c.styles[s]);
    data += "], \"labels\": [";
    for (std::size_t k = 0; k < c.labels.size(); ++k) {
      if (k) data += ',';
      append_number(data, c.labels[k]);
    }
    data += "], \"pos\": [";
    for (std::size_t k = 0; k < pos.size(); ++k) {
      if (k) data += ',';
      append_number(data, pos[k]);
    }
    data += "]}";
  }
  data += "]}";
  std::string page = kPage;
  std::string safe_title;
  for (char ch : title) safe_title += (ch == '<' || ch == '>' || ch == '&') ? ' ' : ch;
  for (std::size_t p; (p = page.find("__TITLE__")) != std::string::npos;)
    page.replace(p, 9, safe_title);
  page.replace(page.find("__DATA__"), 8, data);
  return page;
}

void write_viewer(const std::string& path, const std::vector<ViewerClip>& clips,
                  const std::string& title) {
  write_file_atomically(path, viewer_html(clips, title));
}

}  // namespace crbm
