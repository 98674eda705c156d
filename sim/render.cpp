#include "sim/render.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string_view>

#include <fmt/format.h>

namespace swarmtune::sim {
namespace {

constexpr const char* kStateColour[] = {"#1f77b4", "#d62728", "#ff7f0e"};  // explore, stay, back
constexpr int kCanvas = 640;                                               // px

// Arena coordinates (m, y up) to SVG pixels (y down).
struct Frame {
  double scale, half;
  double px(double x) const { return half + x * scale; }
  double py(double y) const { return half - y * scale; }
};

std::string resource_label(const PlacedResource& r, std::size_t i) {
  return fmt::format("r{}{} ({:.2f} m)", i, r.target ? " target" : "", r.radius);
}

// The next character of s from byte at (advanced past it) as a code point, or -1 where the bytes
// there are not well-formed UTF-8 (a stray continuation byte, an overlong form, a surrogate, past
// U+10FFFF, a sequence cut short): then only its first byte is consumed.
long next_code_point(std::string_view s, std::size_t& at) {
  const auto byte = [&s](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned lead = byte(at);
  if (lead < 0x80) {
    ++at;
    return lead;
  }
  const std::size_t length = lead >= 0xC2 && lead <= 0xDF   ? 2
                             : lead >= 0xE0 && lead <= 0xEF ? 3
                             : lead >= 0xF0 && lead <= 0xF4 ? 4
                                                            : 0;
  if (length == 0 || at + length > s.size()) {
    ++at;
    return -1;
  }
  long c = static_cast<long>(lead & (0xFFu >> (length + 1)));
  for (std::size_t k = 1; k < length; ++k) {
    if ((byte(at + k) & 0xC0) != 0x80) {
      ++at;
      return -1;
    }
    c = (c << 6) | static_cast<long>(byte(at + k) & 0x3F);
  }
  const long least[] = {0, 0, 0x80, 0x800, 0x10000};
  if (c < least[length] || c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) {
    ++at;
    return -1;
  }
  at += length;
  return c;
}

// Text pasted between tags of the SVG or the HTML page (element text, <title> included): it can
// only ever read as characters. &, < and > become references (so no tag, entity, comment or
// "]]>" can start), and what XML 1.0 does not allow in a document at all, even as a reference
// (C0 controls other than tab, LF and CR, U+FFFE, U+FFFF), or bytes that are not UTF-8, become
// U+FFFD: the SVG stays well-formed. Ordinary text comes out as it went in.
std::string element_text(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t at = 0; at < s.size();) {
    const std::size_t from = at;
    const long c = next_code_point(s, at);
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c < 0 || (c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0xFFFE || c == 0xFFFF)
      out += "\xEF\xBF\xBD";  // U+FFFD, the replacement character
    else out.append(s.substr(from, at - from));
  }
  return out;
}

}  // namespace

std::string render_svg(const RunPicture& pic) {
  const Frame f{(kCanvas / 2 - 20) / pic.arena_radius, kCanvas / 2.0};
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"sans-serif\" font-size=\"12\">\n",
      kCanvas, kCanvas + 40);
  out += fmt::format("<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
  out += fmt::format("<text x=\"10\" y=\"{}\">{}</text>\n", kCanvas + 25, element_text(pic.title));
  out += fmt::format(
      "<circle cx=\"{0}\" cy=\"{0}\" r=\"{1:.2f}\" fill=\"#f4f4f4\" stroke=\"black\" stroke-width=\"2\"/>\n", f.half,
      pic.arena_radius * f.scale);
  for (std::size_t i = 0; i < pic.resources.size(); ++i) {
    const PlacedResource& r = pic.resources[i];
    out += fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"{}\" fill-opacity=\"0.5\"/>\n",
                       f.px(r.x), f.py(r.y), r.radius * f.scale, r.target ? "#2ca02c" : "#8c8c8c");
  }
  // Trails: one polyline per robot through its sampled poses.
  std::vector<std::string> trails(static_cast<std::size_t>(pic.robots));
  for (const PoseSample& p : pic.poses)
    trails[static_cast<std::size_t>(p.robot)] += fmt::format("{:.1f},{:.1f} ", f.px(p.x), f.py(p.y));
  for (std::size_t i = 0; i < trails.size(); ++i) {
    const double hue = 360.0 * static_cast<double>(i) / static_cast<double>(std::max<std::size_t>(1, trails.size()));
    out += fmt::format(
        "<polyline points=\"{}\" fill=\"none\" stroke=\"hsl({:.0f},70%,45%)\" stroke-opacity=\"0.25\" "
        "stroke-width=\"1\"/>\n",
        trails[i], hue);
  }
  // Final positions, coloured by state, with a heading tick.
  if (!pic.poses.empty()) {
    const double t_end = pic.poses.back().t;
    for (const PoseSample& p : pic.poses) {
      if (p.t != t_end) continue;
      const double br = pic.body_radius * f.scale;
      out += fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"{}\" stroke=\"black\"/>\n", f.px(p.x),
                         f.py(p.y), br, kStateColour[static_cast<int>(p.state)]);
      out += fmt::format("<line x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" stroke=\"black\"/>\n",
                         f.px(p.x), f.py(p.y), f.px(p.x + pic.body_radius * std::cos(p.heading)),
                         f.py(p.y + pic.body_radius * std::sin(p.heading)));
    }
    out += fmt::format(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">t = {:g} s · robots: "
        "<tspan fill=\"{}\">explore</tspan> <tspan fill=\"{}\">stay</tspan> "
        "<tspan fill=\"{}\">back</tspan></text>\n",
        kCanvas - 10, kCanvas + 25, t_end, kStateColour[0], kStateColour[1], kStateColour[2]);
  }
  // Resource labels last, with a white halo, so that an hour of trails cannot bury them.
  for (std::size_t i = 0; i < pic.resources.size(); ++i)
    out += fmt::format(
        "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\" font-weight=\"bold\" "
        "stroke=\"white\" stroke-width=\"4\" paint-order=\"stroke\">{}</text>\n",
        f.px(pic.resources[i].x), f.py(pic.resources[i].y), element_text(resource_label(pic.resources[i], i)));
  out += "</svg>\n";
  return out;
}

std::string render_replay_html(const RunPicture& pic, const OccupancyTrace& trace) {
  // Data as compact JSON arrays: a frame is a list of [x, y, heading, state], one per robot, in mm
  // and mrad (the page iterates a frame's robots, so each robot must be its own array).
  std::string frames = "[";
  std::string times = "[";
  std::size_t i = 0;
  bool first_frame = true;
  while (i < pic.poses.size()) {
    const double t = pic.poses[i].t;
    if (!first_frame) {
      frames += ",";
      times += ",";
    }
    first_frame = false;
    times += fmt::format("{:g}", t);
    frames += "[";
    bool first = true;
    for (; i < pic.poses.size() && pic.poses[i].t == t; ++i) {
      const PoseSample& p = pic.poses[i];
      frames += fmt::format("{}[{},{},{},{}]", first ? "" : ",", std::lround(p.x * 1000), std::lround(p.y * 1000),
                            std::lround(p.heading * 1000), static_cast<int>(p.state));
      first = false;
    }
    frames += "]";
  }
  frames += "]";
  times += "]";
  std::string res = "[";
  for (std::size_t k = 0; k < pic.resources.size(); ++k) {
    const PlacedResource& r = pic.resources[k];
    res += fmt::format("{}{{\"x\":{},\"y\":{},\"r\":{},\"target\":{},\"appears\":{}}}", k ? "," : "", r.x, r.y,
                       r.radius, r.target, r.appears_at);
  }
  res += "]";
  std::string occ = "[";
  for (std::size_t row = 0; row < trace.samples(); ++row) {
    occ += row ? ",[" : "[";
    occ += fmt::format("{:g}", trace.times[row]);
    for (std::size_t c = 0; c < trace.columns(); ++c)
      occ += fmt::format(",{:g}", trace.counts[row * trace.columns() + c]);
    occ += "]";
  }
  occ += "]";

  std::string html = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>swarmtune replay: @TITLE@</title>
<style>
body{font-family:sans-serif;margin:16px;background:#fafafa;color:#222}
#wrap{display:flex;gap:16px;flex-wrap:wrap;align-items:flex-start}
canvas{background:white;border:1px solid #ccc;flex:none}
#controls{margin:8px 0;display:flex;gap:8px;align-items:center}
#slider{width:420px}
.legend span{display:inline-block;width:10px;height:10px;border-radius:5px;margin:0 4px 0 10px}
</style></head><body>
<h3>swarmtune replay: @TITLE@</h3>
<div id="controls"><button id="play">Pause</button>
<label>speed <select id="speed"><option>1</option><option>10</option><option selected>30</option><option>100</option><option>300</option></select>× real time</label>
<input id="slider" type="range" min="0" value="0"><span id="clock"></span></div>
<div class="legend">robot state:<span style="background:#1f77b4"></span>explore<span style="background:#d62728"></span>stay<span style="background:#ff7f0e"></span>back to resource</div>
<div id="wrap"><canvas id="arena" width="560" height="560"></canvas><canvas id="occ" width="560" height="300"></canvas></div>
<script>
const ARENA=@ARENA@, BODY=@BODY@, RES=@RES@, TIMES=@TIMES@, FRAMES=@FRAMES@, OCC=@OCC@;
const STATE=['#1f77b4','#d62728','#ff7f0e'];
const RCOL=(r,k)=>r.target?'#2ca02c':'#8c8c8c';
const cv=document.getElementById('arena'),cx=cv.getContext('2d');
const ov=document.getElementById('occ'),ox=ov.getContext('2d');
const slider=document.getElementById('slider');slider.max=TIMES.length-1;
let frame=0,playing=true,last=null,tsim=TIMES[0]||0;
const S=(cv.width/2-10)/ARENA,H=cv.width/2;
function drawArena(k){const t=TIMES[k];cx.clearRect(0,0,cv.width,cv.height);
 cx.beginPath();cx.arc(H,H,ARENA*S,0,2*Math.PI);cx.fillStyle='#f4f4f4';cx.fill();cx.lineWidth=2;cx.stroke();
 RES.forEach((r,i)=>{if(t<r.appears)return;cx.beginPath();cx.arc(H+r.x*S,H-r.y*S,r.r*S,0,2*Math.PI);
  cx.fillStyle=RCOL(r,i);cx.globalAlpha=0.5;cx.fill();cx.globalAlpha=1;cx.fillStyle='#000';
  cx.fillText('r'+i+(r.target?' target':''),H+r.x*S-20,H-r.y*S);});
 for(const p of FRAMES[k]||[]){const x=H+p[0]/1000*S,y=H-p[1]/1000*S,h=p[2]/1000;cx.beginPath();
  cx.arc(x,y,BODY*S,0,2*Math.PI);cx.fillStyle=STATE[p[3]];cx.fill();cx.lineWidth=1;cx.stroke();
  cx.beginPath();cx.moveTo(x,y);cx.lineTo(x+Math.cos(h)*BODY*S,y-Math.sin(h)*BODY*S);cx.stroke();}
 document.getElementById('clock').textContent=' t = '+t.toFixed(0)+' s';}
function drawOcc(t){ox.clearRect(0,0,ov.width,ov.height);if(!OCC.length)return;const T=OCC[OCC.length-1][0]||1;
 let N=0;for(let c=1;c<OCC[0].length;c++)N+=OCC[0][c];const L=40,B=ov.height-25,W=ov.width-L-10,Hh=B-10;
 ox.strokeStyle='#000';ox.strokeRect(L,10,W,Hh);ox.fillStyle='#000';ox.fillText('robots',2,14);ox.fillText('0',L-12,B);
 ox.fillText(String(N),L-20,16);ox.fillText('time (s) 0 … '+T,L,B+18);
 const cols=['#1f77b4'].concat(RES.map(RCOL));const names=['outside'].concat(RES.map((r,i)=>'r'+i+(r.target?' target':'')));
 for(let c=1;c<OCC[0].length;c++){ox.beginPath();ox.strokeStyle=cols[c-1];ox.lineWidth=1.5;
  OCC.forEach((row,i)=>{const x=L+row[0]/T*W,y=B-row[c]/N*Hh;i?ox.lineTo(x,y):ox.moveTo(x,y);});ox.stroke();
  ox.fillStyle=cols[c-1];ox.fillText(names[c-1],L+W-90,24+14*c);}
 ox.strokeStyle='#999';ox.beginPath();ox.moveTo(L+t/T*W,10);ox.lineTo(L+t/T*W,B);ox.stroke();}
function show(k){frame=Math.max(0,Math.min(TIMES.length-1,k));slider.value=frame;drawArena(frame);drawOcc(TIMES[frame]);}
function tick(now){if(last===null)last=now;const dt=(now-last)/1000;last=now;
 if(playing&&TIMES.length){tsim+=dt*Number(document.getElementById('speed').value);
  let k=frame;while(k+1<TIMES.length&&TIMES[k+1]<=tsim)k++;if(k===TIMES.length-1&&tsim>TIMES[k])playing=false;show(k);}
 requestAnimationFrame(tick);}
document.getElementById('play').onclick=()=>{playing=!playing;if(playing&&frame===TIMES.length-1){frame=0;tsim=TIMES[0];}
 document.getElementById('play').textContent=playing?'Pause':'Play';};
slider.oninput=()=>{show(Number(slider.value));tsim=TIMES[frame];};
show(0);
// #t=SECONDS opens the replay paused at that time; #t=...&readback also writes the arena canvas
// (a PNG data URL) and both canvases' on-page sizes into <pre id="readback">, so that a headless
// browser can check what was drawn.
const Q=new URLSearchParams(location.hash.slice(1));
if(Q.has('t')){const t=Number(Q.get('t'));let k=0;while(k+1<TIMES.length&&TIMES[k+1]<=t)k++;
 playing=false;document.getElementById('play').textContent='Play';show(k);tsim=TIMES[k];}
if(Q.has('readback')){const size=c=>{const r=c.getBoundingClientRect();return {width:c.width,height:c.height,
  css_width:r.width,css_height:r.height};};const pre=document.createElement('pre');pre.id='readback';
 pre.textContent=JSON.stringify({t:TIMES[frame],arena:cv.toDataURL('image/png'),arena_size:size(cv),occ_size:size(ov)});
 document.body.appendChild(pre);}
requestAnimationFrame(tick);
</script></body></html>
)HTML";
  // The placeholders in the order the template has them, each looked for after the text put in
  // before it: a title that itself reads "@ARENA@" stays text and cannot take the script's place.
  std::size_t from = 0;
  const auto put = [&html, &from](const std::string& key, const std::string& value) {
    const auto at = html.find(key, from);
    if (at == std::string::npos) return;
    html.replace(at, key.size(), value);
    from = at + value.size();
  };
  const std::string title = element_text(pic.title);
  put("@TITLE@", title);
  put("@TITLE@", title);
  put("@ARENA@", fmt::format("{}", pic.arena_radius));
  put("@BODY@", fmt::format("{}", pic.body_radius));
  put("@RES@", res);
  put("@TIMES@", times);
  put("@FRAMES@", frames);
  put("@OCC@", occ);
  return html;
}

}  // namespace swarmtune::sim
