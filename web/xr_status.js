// The headset's heads-up display text (docs/xr.md, "The HUD"): what the operator needs to know,
// from ulna's state and the page's own measurements, as lines of { text, level } with level
// 'ok', 'warn' or 'error'. Pure: no DOM, no canvas (web/xr.js draws the lines).
//
//   state: the latest state message (null before the first): modes, avoidance, resume (what a
//          side in its safe stop waits for), xr (the calibration, who holds control, the clutch
//          and the stop, the buttons, the latencies), finished.
//   ulna:  the page's window.ulna: hasToken (opened with #token=…), pageId (its name in "page"),
//          frameAge (the camera frames' ages [ms]), handPrompt (the glove poses' prompt),
//          overlayRemaining (how long the calibrated arms are still drawn [s], 0 none).

const SIDES = ['right', 'left'];

function clock(epochSeconds) {  // HH:MM:SS, the page's local time
  if (!Number.isFinite(epochSeconds)) return '–';
  return new Date(epochSeconds * 1000).toTimeString().slice(0, 8);
}

function modeLines(state) {
  const modes = state.modes || ['–', '–'];
  const avoid = (state.avoidance || []).map(a => a.toFixed(2)).join(' / ');
  const level = modes.includes('safe_stop') ? 'error' : modes.some(m => m !== 'tracking') ? 'warn' : 'ok';
  const out = [{ text: `modes ${modes.join(' / ')}   avoidance ${avoid || '–'}`, level }];
  (state.resume || []).forEach((r, s) => {
    if (modes[s] !== 'safe_stop' || !r) return;
    if (r.latched) {
      out.push({ text: `${SIDES[s]} arm stopped after repeated faults: held until re-engaged`, level: 'error' });
    } else {
      const samples = r.need_samples > 0 ? ` (${r.need_samples} more samples)` : '';
      out.push({ text: `${SIDES[s]} arm stopped: resuming needs ${r.need_s.toFixed(1)} s of good input${samples}`, level: 'warn' });
    }
  });
  return out;
}

function controlLines(xr, ulna) {
  if (!ulna.hasToken) return [{ text: 'read-only: open this page with #token=… (printed by ulna) to control', level: 'warn' }];
  const c = xr.control || {};
  const after = c.takeover_after_s ?? 5;
  if (!c.holder) return [{ text: 'control is free: this page takes it with its first frame', level: 'warn' }];
  if (c.holder.page !== ulna.pageId) {
    return [{ text: `another page holds control since ${clock(c.holder.since)}: free when it releases, closes or is silent ${after} s`,
              level: 'error' }];
  }
  const out = [{ text: `this page holds control (since ${clock(c.holder.since)})`, level: 'ok' }];
  if (c.refused && c.refused.ago_s < 10) {
    out.push({ text: `another page asked for control ${c.refused.ago_s.toFixed(0)} s ago: refused (free after ${after} s silent)`,
               level: 'warn' });
  }
  return out;
}

function calibrationLines(xr, ulna) {
  const cal = xr.calibration || { calibrated: !!xr.calibrated };
  const prompt = ulna.handPrompt;
  if (!cal.calibrated) {
    const out = [{ text: 'NOT calibrated: arms hanging, palms back, look ahead, press A or X', level: 'warn' }];
    if (cal.refused) out.unshift({ text: `calibration refused: ${cal.refused}`, level: 'error' });
    return out;
  }
  const out = [];
  if (cal.refused) out.push({ text: `re-calibration refused: ${cal.refused}`, level: 'warn' });
  const arms = cal.arms_xr;
  let taken = '';
  if (arms && arms.right && arms.left) {  // what was taken: the shoulders' spacing, the arm's length
    const d = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    taken = `: shoulders ${d(arms.right.shoulder, arms.left.shoulder).toFixed(2)} m apart, arms ${d(arms.right.shoulder, arms.right.tracker).toFixed(2)} m`;
  }
  out.push({ text: `calibrated${taken}`, level: 'ok' });
  if (ulna.overlayRemaining > 0) {
    out.push({ text: `the calibrated arms are drawn (${Math.ceil(ulna.overlayRemaining)} s): they should lie on yours`, level: 'ok' });
  }
  if (cal.confirm) out.push({ text: `press A or X again within ${cal.confirm_within_s ?? 3} s to re-calibrate`, level: 'warn' });
  if (prompt) {
    out.push({ text: prompt.done ? `hand poses recorded (${prompt.count})`
                     : prompt.waiting ? `hand pose ${prompt.index + 1}/${prompt.count}: show both hands`
                     : `hand pose ${prompt.index + 1}/${prompt.count}: ${prompt.hold ? 'HOLD' : 'take'} ${prompt.pose.replaceAll('_', ' ')}`,
               level: 'ok' });
  }
  return out;
}

function clutchLines(xr) {
  const c = xr.clutch;
  if (!c) return [];
  if (c.ending) return [{ text: 'the session is ending', level: 'error' }];
  if (c.stopped) return [{ text: `STOPPED: B or Y engages again; hold a thumbstick ${c.end_hold_s ?? 2} s to end the session`, level: 'error' }];
  if (!c.engaged && xr.calibration && xr.calibration.calibrated) return [{ text: 'disengaged: the arms hold; B or Y engages', level: 'warn' }];
  return [];
}

/// The HUD's lines for a state, as the page sees it.
export function hudLines(state, ulna) {
  const s = state || {};
  const u = ulna || {};
  const xr = s.xr || {};
  const lines = modeLines(s);
  if (s.finished) lines.push({ text: 'the run has ended', level: 'error' });
  const control = controlLines(xr, u);
  lines.push(...control);
  const holding = u.hasToken && xr.control && xr.control.holder && xr.control.holder.page === u.pageId;
  if (u.hasToken && (holding || !xr.control)) {  // the operator's own lines only for the page that holds control
    lines.push(...calibrationLines(xr, u), ...clutchLines(xr));
    lines.push({ text: 'A/X calibrate · B/Y clutch · grip shows the calibration · thumbstick stop (hold 2 s: end)', level: 'ok' });
  }
  const ages = u.frameAge || [];
  const age = ages.length ? ages[ages.length - 1] : NaN;
  const ms = xr.input_to_command_ms;
  lines.push({ text: `camera frame age ${Number.isFinite(age) ? age.toFixed(0) : '–'} ms   input to command ${ms >= 0 ? ms.toFixed(1) : '–'} ms`,
               level: 'ok' });
  return lines;
}
