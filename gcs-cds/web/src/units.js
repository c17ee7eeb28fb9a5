// Pilot's units from the bridge's SI frame (the MAVLink units): the display does the conversion, so that a
// wrong conversion is a fault of the display under test, not of the bridge.
export const KNOTS_PER_MPS = 3600 / 1852
export const FEET_PER_M = 1 / 0.3048
export const FPM_PER_MPS = 60 * FEET_PER_M
