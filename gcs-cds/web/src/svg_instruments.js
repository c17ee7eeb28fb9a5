// What steelseries does not draw, as SVG: the airspeed tape (a moving scale behind a fixed readout window),
// the turn coordinator (a banking aircraft symbol over its scale marks) and a digital readout (the altimeter's
// counter, clear of its needles).
const NS = 'http://www.w3.org/2000/svg'

function el (parent, name, attrs, text) {
  const e = document.createElementNS(NS, name)
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v)
  if (text !== undefined) e.textContent = text
  parent.appendChild(e)
  return e
}

export function drawTape (svg, scale) {
  const w = scale.tape_width_px
  const h = scale.tape_height_px
  el(svg, 'rect', { x: 0, y: 0, width: w, height: h, fill: '#111' })
  const strip = el(svg, 'g', { id: 'asi-tape-strip' })
  for (let kt = scale.min_kt; kt <= scale.max_kt + 20; kt += 5) {
    const y = -kt * scale.tape_px_per_kt
    el(strip, 'line', { x1: w - 18, x2: w, y1: y, y2: y, stroke: '#eee', 'stroke-width': 2 })
    if (kt % 10 === 0) el(strip, 'text', { x: w - 24, y: y + 5, fill: '#eee', 'font-size': 14, 'text-anchor': 'end', 'font-family': 'DejaVu Sans Mono, monospace' }, String(kt))
  }
  // the readout window: the tape's value as digits (read by OCR)
  drawReadout(el(svg, 'g', { transform: `translate(4 ${h / 2 - 20})` }), { width_px: w - 20, height_px: 40, face: '#fff', digits: '#000' })
  el(svg, 'polygon', { points: `${w - 16},${h / 2 - 8} ${w - 4},${h / 2} ${w - 16},${h / 2 + 8}`, fill: '#fff' })
}

export function setTape (svg, scale, kt) {
  svg.querySelector('#asi-tape-strip').setAttribute('transform', `translate(0 ${scale.tape_height_px / 2 + kt * scale.tape_px_per_kt})`)
  setReadout(svg, kt)
}

export function drawTurnCoordinator (svg, scale) {
  el(svg, 'circle', { cx: 0, cy: 0, r: 118, fill: '#111', stroke: '#666', 'stroke-width': 4 })
  for (const mark of [0, ...scale.marks_deg, ...scale.marks_deg.map((m) => -m)]) {
    // marks below the horizon line, where the symbol's wing tips point at that bank
    const a = (mark * Math.PI) / 180
    el(svg, 'line', { x1: 100 * Math.cos(a), y1: 100 * Math.sin(a), x2: 114 * Math.cos(a), y2: 114 * Math.sin(a), stroke: '#eee', 'stroke-width': 3 })
    el(svg, 'line', { x1: -100 * Math.cos(a), y1: -100 * Math.sin(a), x2: -114 * Math.cos(a), y2: -114 * Math.sin(a), stroke: '#eee', 'stroke-width': 3 })
  }
  el(svg, 'text', { x: -70, y: 70, fill: '#eee', 'font-size': 20, 'text-anchor': 'middle' }, 'L')
  el(svg, 'text', { x: 70, y: 70, fill: '#eee', 'font-size': 20, 'text-anchor': 'middle' }, 'R')
  el(svg, 'text', { x: 0, y: -60, fill: '#eee', 'font-size': 12, 'text-anchor': 'middle' }, 'TURN COORDINATOR')
  const symbol = el(svg, 'g', { id: 'tc-symbol' })
  el(symbol, 'rect', { x: -88, y: -4, width: 176, height: 8, fill: '#ff9900' })
  el(symbol, 'circle', { cx: 0, cy: 0, r: 10, fill: '#ff9900' })
  el(symbol, 'rect', { x: -3, y: -24, width: 6, height: 16, fill: '#ff9900' })
}

export function setTurnCoordinator (svg, bankDeg) {
  svg.querySelector('#tc-symbol').setAttribute('transform', `rotate(${bankDeg})`)
}

// A digital readout: the value rounded to a whole number, in bold digits on a plain face.
export function drawReadout (parent, readout) {
  el(parent, 'rect', { x: 0, y: 0, width: readout.width_px, height: readout.height_px, fill: readout.face, stroke: '#888', 'stroke-width': 2 })
  el(parent, 'text', { class: 'readout', x: readout.width_px / 2, y: readout.height_px / 2 + 11, fill: readout.digits, 'font-size': 30, 'font-weight': 'bold', 'text-anchor': 'middle', 'font-family': 'DejaVu Sans Mono, monospace' }, '0')
}

export function setReadout (parent, value) {
  parent.querySelector('text.readout').textContent = String(Math.round(value))
}
