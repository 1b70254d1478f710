#include "warehouse/replay_html.h"

#include "warehouse/replay_svg.h"

namespace interrap::warehouse {

namespace {

// The title as plain text: letters, digits and . _ - / : and spaces kept, anything else (which HTML or
// the script would read as markup) becomes '_'.
std::string plain(const std::string& title) {
  std::string out;
  for (const char c : title) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_' || c == '-' || c == '/' || c == ':' || c == ' ' || c == ',';
    out += keep ? c : '_';
  }
  return out;
}

// The page's style and script; the data comes between them.
constexpr const char* kHead = R"(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>%TITLE%</title>
<style>
body { font: 14px sans-serif; margin: 12px; background: #fff; color: #222; }
#controls { display: flex; gap: 10px; align-items: center; margin-bottom: 8px; }
#step { flex: 1; max-width: 900px; }
canvas { border: 1px solid #ccc; image-rendering: pixelated; }
</style>
</head>
<body>
<h1 style="font-size: 16px">%TITLE%</h1>
<div id="controls">
<button id="play" type="button">play</button>
<input id="step" type="range" min="0" max="0" value="0">
<span id="label">t = 0</span>
<label>speed <select id="speed">
<option value="1">1 step/s</option><option value="5">5 steps/s</option>
<option value="10" selected>10 steps/s</option><option value="25">25 steps/s</option>
<option value="100">100 steps/s</option></select></label>
</div>
<canvas id="floor"></canvas>
<script>
)";

constexpr const char* kScript = R"(
(function () {
  const cell = 8;
  const canvas = document.getElementById('floor');
  canvas.width = replay.width * cell;
  canvas.height = replay.height * cell;
  const g = canvas.getContext('2d');
  const floor = document.createElement('canvas');
  floor.width = canvas.width;
  floor.height = canvas.height;
  const f = floor.getContext('2d');
  f.fillStyle = '#f4f4f4';
  f.fillRect(0, 0, floor.width, floor.height);
  f.fillStyle = '#444';
  for (let y = 0; y < replay.height; ++y)
    for (let x = 0; x < replay.width; ++x)
      if (replay.blocked[y * replay.width + x] === '1') f.fillRect(x * cell, y * cell, cell, cell);
  f.lineWidth = 1.5;
  replay.goals.forEach(function (goal, i) {
    f.strokeStyle = replay.colours[i];
    f.beginPath();
    f.moveTo(goal[0] * cell + 1, goal[1] * cell + 1);
    f.lineTo(goal[0] * cell + cell - 1, goal[1] * cell + cell - 1);
    f.moveTo(goal[0] * cell + cell - 1, goal[1] * cell + 1);
    f.lineTo(goal[0] * cell + 1, goal[1] * cell + cell - 1);
    f.stroke();
  });
  const slider = document.getElementById('step');
  const label = document.getElementById('label');
  const button = document.getElementById('play');
  const speed = document.getElementById('speed');
  slider.max = String(replay.steps - 1);
  let time = 0;
  let playing = false;
  let last = null;
  function draw() {
    const t = Math.min(Math.floor(time), replay.steps - 1);
    const u = Math.min(t + 1, replay.steps - 1);
    const a = time - t;
    g.drawImage(floor, 0, 0);
    for (let i = 0; i < replay.agents; ++i) {
      const p = replay.frames[t][i], q = replay.frames[u][i];
      const x = (p % replay.width) * (1 - a) + (q % replay.width) * a;
      const y = Math.floor(p / replay.width) * (1 - a) + Math.floor(q / replay.width) * a;
      g.fillStyle = replay.colours[i];
      g.beginPath();
      g.arc(x * cell + cell / 2, y * cell + cell / 2, cell * 0.4, 0, 2 * Math.PI);
      g.fill();
    }
    slider.value = String(t);
    label.textContent = 't = ' + t + ' / ' + (replay.steps - 1) + ', ' + replay.agents + ' agents';
  }
  function tick(now) {
    if (!playing) return;
    if (last !== null) time += (now - last) / 1000 * Number(speed.value);
    last = now;
    if (time >= replay.steps - 1) { time = replay.steps - 1; playing = false; button.textContent = 'play'; }
    draw();
    if (playing) requestAnimationFrame(tick);
  }
  button.addEventListener('click', function () {
    playing = !playing;
    button.textContent = playing ? 'pause' : 'play';
    if (playing) {
      if (time >= replay.steps - 1) time = 0;
      last = null;
      requestAnimationFrame(tick);
    }
  });
  slider.addEventListener('input', function () { time = Number(slider.value); draw(); });
  document.addEventListener('keydown', function (e) { if (e.key === ' ') { e.preventDefault(); button.click(); } });
  draw();
})();
</script>
</body>
</html>
)";

void replace_all(std::string& text, const std::string& what, const std::string& with) {
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + with.size()))
    text.replace(at, what.size(), with);
}

}  // namespace

std::string replay_html(const GridMap& map, const std::vector<Cell>& goals, const Plan& plan,
                        const std::string& title) {
  const std::size_t agents = plan.empty() ? 0 : plan.front().size();
  std::string out = kHead;
  replace_all(out, "%TITLE%", plain(title));
  out += "const replay = {\"width\":" + std::to_string(map.width) +
         ",\"height\":" + std::to_string(map.height) + ",\"agents\":" + std::to_string(agents) +
         ",\"steps\":" + std::to_string(plan.size()) + ",\n\"blocked\":\"";
  for (const std::uint8_t b : map.blocked)
    out += b != 0 ? '1' : '0';
  out += "\",\n\"goals\":[";
  for (std::size_t i = 0; i < goals.size() && i < agents; ++i)
    out += (i == 0 ? "[" : ",[") + std::to_string(goals[i].x) + "," + std::to_string(goals[i].y) + "]";
  out += "],\n\"colours\":[";
  for (std::size_t i = 0; i < agents; ++i)
    out += (i == 0 ? "\"" : ",\"") + agent_colour(i) + "\"";
  out += "],\n\"frames\":[\n";
  for (std::size_t t = 0; t < plan.size(); ++t) {
    out += '[';
    for (std::size_t i = 0; i < agents; ++i) {
      if (i != 0) out += ',';
      out += std::to_string(static_cast<long>(plan[t][i].y) * map.width + plan[t][i].x);
    }
    out += t + 1 < plan.size() ? "],\n" : "]\n";
  }
  out += "]};\n";
  out += kScript;
  return out;
}

}  // namespace interrap::warehouse
