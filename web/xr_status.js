// The headset's HUD text (docs/xr.md, "The HUD"): what the operator is told, line by line, from
// ulna's state (the WebSocket's JSON) and the page's own measurements (window.ulna). Each line is
// { text, level }, level 'ok' | 'warn' | 'error' (drawn in colours); xr.js lays them out.
export function hudLines(state, ulna) {
  const s = state || {};
  const xr = s.xr || {};
  const age = ulna.frameAge.length ? ulna.frameAge[ulna.frameAge.length - 1] : NaN;
  const prompt = ulna.handPrompt;
  return [
    { text: `modes ${(s.modes || ['–', '–']).join(' / ')}   avoidance ${(s.avoidance || []).map(a => a.toFixed(2)).join(' / ')}`, level: 'ok' },
    { text: !xr.calibrated ? 'NOT calibrated: arms hanging, palms back, press A or X'
            : prompt ? (prompt.done ? `hand poses recorded (${prompt.count})`
                        : prompt.waiting ? `hand pose ${prompt.index + 1}/${prompt.count}: show both hands`
                        : `hand pose ${prompt.index + 1}/${prompt.count}: ${prompt.hold ? 'HOLD' : 'take'} ${prompt.pose.replaceAll('_', ' ')}`)
            : 'calibrated',
      level: xr.calibrated ? 'ok' : 'warn' },
    { text: `camera frame age ${Number.isFinite(age) ? age.toFixed(0) : '–'} ms   input to command ${xr.input_to_command_ms >= 0 ? xr.input_to_command_ms.toFixed(1) : '–'} ms`, level: 'ok' },
  ];
}
