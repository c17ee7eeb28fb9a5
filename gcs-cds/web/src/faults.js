// Display faults, off by default; `?faults=asi_split,alt_lag` switches them on for one page load (README.md
// lists each with the constraint that exposes it). Their parameters are in display.json.
import display from '../../src/gcs_cds/display.json'

const PARAMS = display.faults

export function parseFaults (search) {
  const names = (new URLSearchParams(search).get('faults') || '').split(',').filter(Boolean)
  const unknown = names.filter((n) => !(n in PARAMS))
  if (unknown.length) throw new Error(`unknown display fault(s) ${unknown.join(', ')}; known: ${Object.keys(PARAMS).join(', ')}`)
  return new Set(names)
}

// Turns the true values in pilot units into what the instruments show. `state` carries what a fault
// remembers between frames (the first value of a frozen needle, the history of a lagging altimeter).
export function applyFaults (faults, truth, state) {
  const shown = { ...truth, asiTapeKt: truth.airspeedKt, asiNeedleKt: truth.airspeedKt, asiHidden: false, tcBankDeg: truth.bankDeg }
  const on = (name) => faults.has(name)
  if (on('asi_frozen')) {
    state.frozenKt ??= truth.airspeedKt
    shown.asiNeedleKt = shown.asiTapeKt = state.frozenKt
  }
  if (on('asi_clip')) shown.asiNeedleKt = Math.min(shown.asiNeedleKt, PARAMS.asi_clip.at_kt)
  if (on('asi_split') && shown.asiNeedleKt > PARAMS.asi_split.above_kt) shown.asiTapeKt = shown.asiNeedleKt + PARAMS.asi_split.tape_offset_kt
  if (on('asi_zorder')) shown.asiHidden = true
  if (on('alt_units')) shown.altitudeFt = truth.altitudeM
  if (on('alt_lag')) {
    state.altHistory ??= []
    state.altHistory.push([truth.timeS, shown.altitudeFt])
    while (state.altHistory.length > 1 && state.altHistory[1][0] <= truth.timeS - PARAMS.alt_lag.seconds) state.altHistory.shift()
    shown.altitudeFt = state.altHistory[0][1]
  }
  const band = PARAMS.alt_band
  if (on('alt_band') && shown.altitudeFt >= band.from_ft && shown.altitudeFt < band.to_ft) shown.altitudeFt += band.offset_ft
  // the turn coordinator's symbol stops at its scale's end (limit_deg), unless tc_overscale
  const limit = display.TurnCoordinator.limit_deg
  if (on('tc_left_sign') && shown.tcBankDeg < 0) shown.tcBankDeg = -shown.tcBankDeg
  if (on('tc_overscale')) shown.tcBankDeg *= PARAMS.tc_overscale.gain
  else shown.tcBankDeg = Math.max(-limit, Math.min(limit, shown.tcBankDeg))
  return shown
}
