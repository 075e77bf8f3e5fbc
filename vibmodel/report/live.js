/* vibmodel live report: the parametric FMU's C runtime (WebAssembly) rebuilt as sliders move.
 * window.vibmodel: ready (Promise), parameters(), rebuild(values), state(), frf(omega), transmissibility(omega),
 * reset(), lastUpdateMs (docs/report.md, "Live report"). No network: the module and the tape are
 * embedded in the page (base64, element #live-data). */
(function () {
  'use strict';
  var L = JSON.parse(document.getElementById('live-data').textContent);
  var S = L.sliders, NP = S.length, api = {loaded: false, lastUpdateMs: null, lastRebuildMs: null};
  var ex = null, n = 0, nu = 0, ny = 0, cur = [], modal = null, startCurve = null;
  window.vibmodel = api;

  function b64(s) { var b = atob(s), u = new Uint8Array(b.length); for (var i = 0; i < b.length; i++) u[i] = b.charCodeAt(i); return u; }
  function f64(ptr, len) { return new Float64Array(ex.memory.buffer, ptr, len); }
  function cstr(ptr) {
    var b = new Uint8Array(ex.memory.buffer), e = ptr;
    while (b[e]) e++;
    return new TextDecoder().decode(b.subarray(ptr, e));
  }
  /* Python's repr of a float, so that messages read as the command line's ("got -1.0") */
  function pyrepr(v) {
    if (isNaN(v)) return 'nan';
    if (!isFinite(v)) return v > 0 ? 'inf' : '-inf';
    if (v === 0) return 1 / v < 0 ? '-0.0' : '0.0';
    var m = v.toExponential().split('e'), mant = m[0], exp = parseInt(m[1], 10), neg = mant[0] === '-';
    var d = (neg ? mant.slice(1) : mant).replace('.', ''), s;
    if (exp < -4 || exp >= 16) s = d[0] + (d.length > 1 ? '.' + d.slice(1) : '') + 'e' + (exp < 0 ? '-' : '+') + (Math.abs(exp) < 10 ? '0' : '') + Math.abs(exp);
    else if (exp >= 0) s = d.length <= exp + 1 ? d + '0'.repeat(exp + 1 - d.length) + '.0' : d.slice(0, exp + 1) + '.' + d.slice(exp + 1);
    else s = '0.' + '0'.repeat(-exp - 1) + d;
    return (neg ? '-' : '') + s;
  }

  /* ---- the model: one build in the module, its modes, FRF and transmissibility ---- */
  function readModal() {
    var w = Array.from(f64(ex.vm_omega(), n)), ph = f64(ex.vm_shapes(), n * n), shapes = [];
    for (var k = 0; k < n; k++) shapes.push(Array.from(ph.subarray(k * n, (k + 1) * n)));
    var c = Array.from(f64(ex.vm_damping(), n)), M = Array.from(f64(ex.vm_mass(), n * n));
    return {eigenpulsations: w, shapes: shapes, c: c, M: M};
  }
  function failure(p, status, touched) {
    if (status === -1) { var k = ex.vm_bad(); return S[k].name + ': ' + cstr(ex.vm_error()) + ', got ' + pyrepr(p[k]); }
    var msg = cstr(ex.vm_error());
    if (L.check_labels.some(function (l) { return msg.indexOf(l) === 0; })) {
      /* a check's label names its field: "body.inertia violates ..." reads as the command line's
         "body.inertia: violates ..." (the check value the FMU logs is left out) */
      msg = msg.replace(/ \(check value [^)]*\)$/, '');
      var p = S.map(function (s) { return s.parameter; }).find(function (q) { return msg.indexOf(q + ' ') === 0; });
      return p ? p + ': ' + msg.slice(p.length + 1) : msg;
    }
    /* no field in the message: name the scalars just set (else those that differ from the last good build) */
    var changed = (touched && touched.length ? touched : S.map(function (s, k) { return k; }).filter(function (k) { return p[k] !== cur[k]; }))
      .map(function (k) { return S[k].name; });
    return (changed.length ? changed.join(', ') : 'parameters') + ': ' + msg;
  }
  function build(p, touched) {
    var t0 = performance.now(), v = f64(ex.vm_params(), NP);
    for (var k = 0; k < NP; k++) v[k] = p[k];
    var status = ex.vm_rebuild();
    api.lastRebuildMs = performance.now() - t0;
    if (status !== 1) return {error: failure(p, status, touched)};
    cur = p.slice();
    modal = readModal();
    return {eigenpulsations: modal.eigenpulsations.slice(), shapes: modal.shapes.map(function (s) { return s.slice(); })};
  }
  function frfRaw(ws) {
    var buf = ex.vm_alloc(8 * ws.length);
    f64(buf, ws.length).set(ws);
    var out = ex.vm_frf(buf, ws.length), per = 2 * ny * nu, h = f64(out, ws.length * per).slice();
    ex.vm_free(buf);
    return h;
  }
  function frf(omega) {
    var ws = Array.isArray(omega) ? omega.map(Number) : [Number(omega)], h = frfRaw(ws), per = 2 * ny * nu;
    var re = [], im = [];
    ws.forEach(function (_, s) {
      var r = [], i = [];
      for (var o = 0; o < ny; o++) {
        r.push([]); i.push([]);
        for (var j = 0; j < nu; j++) { r[o].push(h[s * per + 2 * (o * nu + j)]); i[o].push(h[s * per + 2 * (o * nu + j) + 1]); }
      }
      re.push(r); im.push(i);
    });
    return {omega: Array.isArray(omega) ? ws : ws[0], inputs: L.inputs.slice(), outputs: L.outputs.slice(),
            re: Array.isArray(omega) ? re : re[0], im: Array.isArray(omega) ? im : im[0]};
  }
  /* direct channels of T = U (I + w^2 Phi diag(1/(w_k^2 - w^2 + i w c_k)) Phi^T M) U^-1 (modal, the build's modes) */
  /* per channel r and pulsation s: (re, im) at out[2 * (s * m + r)] */
  function transRaw(ws) {
    var T = L.transmissibility, m = T.U.length, A = [], B = [], out = new Float64Array(2 * ws.length * m);
    for (var k = 0; k < n; k++) {
      var phi = modal.shapes[k], mp = [];
      for (var i = 0; i < n; i++) { var acc = 0; for (var j = 0; j < n; j++) acc += phi[j] * modal.M[j * n + i]; mp.push(acc); }
      A.push([]); B.push([]);
      for (var r = 0; r < m; r++) {
        var a = 0, b = 0;
        for (i = 0; i < n; i++) { a += T.U[r][i] * phi[i]; b += mp[i] * T.Uinv[i][r]; }
        A[k].push(a); B[k].push(b);
      }
    }
    var w2 = modal.eigenpulsations.map(function (x) { return x * x; });
    for (var s = 0; s < ws.length; s++) {
      var w = ws[s];
      for (r = 0; r < m; r++) {
        var x = 1, y = 0;
        for (k = 0; k < n; k++) {
          var dr = w2[k] - w * w, di = w * modal.c[k], dd = dr * dr + di * di, g = w * w * A[k][r] * B[k][r];
          x += g * dr / dd; y -= g * di / dd;
        }
        out[2 * (s * m + r)] = x; out[2 * (s * m + r) + 1] = y;
      }
    }
    return out;
  }
  function transmissibility(omega) {
    if (!L.transmissibility) return {error: 'transmissibility: not available with a rigid chain'};
    var ws = Array.isArray(omega) ? omega.map(Number) : [Number(omega)], m = L.transmissibility.U.length, t = transRaw(ws);
    var re = [], im = [];
    ws.forEach(function (_, s) {
      var rr = [], ii = [];
      for (var r = 0; r < m; r++) { rr.push(t[2 * (s * m + r)]); ii.push(t[2 * (s * m + r) + 1]); }
      re.push(rr); im.push(ii);
    });
    return {omega: Array.isArray(omega) ? ws : ws[0], channels: L.outputs.slice(0, m), re: Array.isArray(omega) ? re : re[0],
            im: Array.isArray(omega) ? im : im[0]};
  }
  function grid(w) {
    var pos = w.filter(function (x) { return x > 0 && isFinite(x); });
    var lo = pos.length ? 0.05 * Math.min.apply(null, pos) : 1, hi = pos.length ? 3 * Math.max.apply(null, pos) : 10, g = [];
    for (var i = 0; i < GRID_POINTS; i++) g.push(lo * Math.pow(hi / lo, i / (GRID_POINTS - 1)));
    var half = Math.max(6 * L.zeta, 0.01);
    pos.forEach(function (p) { for (var j = 0; j < PEAK_POINTS; j++) g.push(p * (1 + half * (2 * j / (PEAK_POINTS - 1) - 1))); });
    return g.sort(function (a, b) { return a - b; });
  }

  /* ---- SVG plots (log pulsation axis) ---- */
  /* the plots' grid: log-spaced points from a twentieth of the lowest mode to three times the highest,
     and points across each resonance, p (1 +- max(6 zeta, 0.01)) */
  var GRID_POINTS = 200, PEAK_POINTS = 21;
  var COLORS = ['#0072b2', '#d55e00', '#009e73', '#cc79a7', '#e69f00', '#56b4e9'];
  function fmt(v) { return Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-2 && v !== 0) ? v.toExponential(1) : String(+v.toPrecision(3)); }
  function panel(curves, y0, h, x0, x1, ylab, W, last, marks) {
    var ys = [];
    curves.forEach(function (c) { c.y.forEach(function (v) { if (isFinite(v)) ys.push(v); }); });
    var lo = Math.min.apply(null, ys), hi = Math.max.apply(null, ys);
    if (!(hi > lo)) { lo -= 1; hi += 1; }
    var L0 = 70, R = 20, X = function (x) { return L0 + (Math.log10(x) - Math.log10(x0)) / (Math.log10(x1) - Math.log10(x0)) * (W - L0 - R); };
    var Y = function (y) { return y0 + h - (y - lo) / (hi - lo) * h; }, s = '';
    s += '<rect x="' + L0 + '" y="' + y0 + '" width="' + (W - L0 - R) + '" height="' + h + '" fill="none" stroke="#999"/>';
    for (var e = Math.ceil(Math.log10(x0)); e <= Math.floor(Math.log10(x1)); e++) {
      var xe = X(Math.pow(10, e));
      s += '<line x1="' + xe + '" y1="' + y0 + '" x2="' + xe + '" y2="' + (y0 + h) + '" stroke="#ddd"/>';
      if (last) s += '<text x="' + xe + '" y="' + (y0 + h + 14) + '" font-size="11" text-anchor="middle">1e' + e + '</text>';
    }
    var raw = (hi - lo) / 6, mag = Math.pow(10, Math.floor(Math.log10(raw))), step = [1, 2, 2.5, 5, 10].map(function (f) { return f * mag; }).find(function (v) { return v >= raw; });
    for (var yv = Math.ceil(lo / step) * step; yv <= hi; yv += step) {     /* 1, 2, 5 x 10^k ticks */
      s += '<line x1="' + L0 + '" y1="' + Y(yv) + '" x2="' + (W - R) + '" y2="' + Y(yv) + '" stroke="#eee"/>';
      s += '<text x="' + (L0 - 4) + '" y="' + (Y(yv) + 4) + '" font-size="11" text-anchor="end">' + fmt(Math.round(yv / step) * step) + '</text>';
    }
    (marks || []).forEach(function (w) { if (w > x0 && w < x1) s += '<line class="mark" x1="' + X(w) + '" y1="' + y0 + '" x2="' + X(w) + '" y2="' + (y0 + h) + '" stroke="#555" stroke-dasharray="2,3"/>'; });
    s += '<text x="14" y="' + (y0 + h / 2) + '" font-size="11" transform="rotate(-90 14 ' + (y0 + h / 2) + ')" text-anchor="middle">' + ylab + '</text>';
    var lx0 = Math.log10(x0), kx = (W - L0 - R) / (Math.log10(x1) - lx0), ky = h / (hi - lo);
    curves.forEach(function (c) {
      var d = [];
      for (var i = 0; i < c.x.length; i++) {
        var x = c.x[i], y = c.y[i];
        if (isFinite(y) && x >= x0 && x <= x1) d.push(Math.round(10 * (L0 + (Math.log10(x) - lx0) * kx)) / 10 + ',' + Math.round(10 * (y0 + h - (y - lo) * ky)) / 10);
      }
      s += '<path class="curve" d="M' + d.join('L') + '" fill="none" stroke="' + c.color + '" stroke-width="1.4"' + (c.dash ? ' stroke-dasharray="5,3"' : '') + '/>';
    });
    return s;
  }
  function plotSVG(title, panels, x0, x1, legend) {
    var W = 720, h = 170, y = 28, s = '';
    panels.forEach(function (p, k) { s += panel(p.curves, y, h, x0, x1, p.ylab, W, k === panels.length - 1, p.marks); y += h + 18; });
    var leg = legend.map(function (c, k) { return '<text x="' + (80 + 230 * (k % 3)) + '" y="' + (y + 22 + 14 * Math.floor(k / 3)) + '" font-size="11" fill="' + c.color + '">' + c.label + '</text>'; }).join('');
    var H = y + 30 + 14 * Math.ceil(legend.length / 3);
    return '<svg xmlns="http://www.w3.org/2000/svg" width="' + W + '" height="' + H + '" viewBox="0 0 ' + W + ' ' + H + '" role="img" aria-label="' + title + '">' +
      '<text x="' + W / 2 + '" y="16" font-size="13" text-anchor="middle">' + title + '</text>' + s +
      '<text x="' + W / 2 + '" y="' + (y + 6) + '" font-size="11" text-anchor="middle">ω (1/s)</text>' + leg + '</svg>';
  }
  function db(re, im) { return 20 * Math.log10(Math.hypot(re, im) + 1e-300); }

  /* ---- the page ---- */
  var el = function (id) { return document.getElementById(id); };
  function pos(k, v) { var s = S[k]; if (s.log) return 1000 * Math.log(v / s.min) / Math.log(s.max / s.min); return 1000 * (v - s.min) / (s.max - s.min); }
  function val(k, x) { var s = S[k]; return s.log ? s.min * Math.pow(s.max / s.min, x / 1000) : s.min + (s.max - s.min) * x / 1000; }
  function channelCurve(ws, h, k, color, label, dash) {
    var pr = L.pairs[k], j = L.inputs.indexOf(pr[0]), o = L.outputs.indexOf(pr[1]), per = 2 * ny * nu, mag = [], ph = [];
    ws.forEach(function (_, s) { var a = h[s * per + 2 * (o * nu + j)], b = h[s * per + 2 * (o * nu + j) + 1]; mag.push(db(a, b)); ph.push(Math.atan2(b, a) * 180 / Math.PI); });
    return [{x: ws, y: mag, color: color, label: label, dash: dash}, {x: ws, y: ph, color: color, dash: dash}];
  }
  function drawBode() {
    var k = +el('live-channel').value, ws = grid(modal.eigenpulsations), live = channelCurve(ws, frfRaw(ws), k, COLORS[0], 'live', false);
    var st = channelCurve(startCurve.ws, startCurve.h, k, '#999', 'file values', true), x0 = Math.min(ws[0], startCurve.ws[0]);
    var x1 = Math.max(ws[ws.length - 1], startCurve.ws[startCurve.ws.length - 1]), pr = L.pairs[k];
    el('live-bode').innerHTML = plotSVG(pr[0] + ' → ' + pr[1] + ' (' + pr[2] + ')', [
      {curves: [st[0], live[0]], ylab: 'dB re 1 ' + pr[2], marks: modal.eigenpulsations}, {curves: [st[1], live[1]], ylab: 'phase (deg)'}],
      x0, x1, [live[0], st[0]]);
  }
  function drawTrans() {
    if (!L.transmissibility) return;
    var ws = grid(modal.eigenpulsations), T = transRaw(ws), m = L.transmissibility.U.length, curves = [];
    L.outputs.slice(0, m).forEach(function (c, r) {
      var y = ws.map(function (_, s) { return db(T[2 * (s * m + r)], T[2 * (s * m + r) + 1]); });
      curves.push({x: ws, y: y, color: COLORS[r % 6], label: 'base ' + c + ' → ' + c});
    });
    el('live-trans').innerHTML = plotSVG('transmissibility, base → platform (absolute), live', [{curves: curves, ylab: 'dB re 1', marks: modal.eigenpulsations}], ws[0], ws[ws.length - 1], curves);
  }
  function drawModes() {
    var w = modal.eigenpulsations, rows = '';
    for (var j = 0; j < n; j++) {
      var k = n - 1 - j, p0 = api.startOmega[k], p = w[k];
      rows += '<tr><td>' + (j + 1) + '</td><td>' + p0.toPrecision(6) + '</td><td class="live-p">' + p.toPrecision(6) + '</td><td>' + (p / (2 * Math.PI)).toPrecision(5) + '</td><td>' + (100 * (p / p0 - 1)).toFixed(2) + ' %</td></tr>';
    }
    el('live-modes').innerHTML = '<table class="live-table"><tr><th>mode</th><th>p, file values (1/s)</th><th>p, live (1/s)</th><th>f, live (Hz)</th><th>change</th></tr>' + rows + '</table>';
    var D = window.vibmodelModeShapes, G = L.shapes;
    if (!D) return;
    for (j = 0; j < n; j++) {
      var phi = modal.shapes[n - 1 - j], ua = [], ub = [], big = 0;
      G.map.forEach(function (seg) {
        var e = seg.map(function (end) { return end.map(function (row) { var s = 0; for (var i = 0; i < n; i++) s += row[i] * phi[i]; return s; }); });
        ua.push(e[0]); ub.push(e[1]); big = Math.max(big, Math.hypot.apply(null, e[0]), Math.hypot.apply(null, e[1]));
      });
      var sc = big > 0 ? G.drawn_fraction * G.size / big : 0, mul = function (v) { return v.map(function (x) { return x * sc; }); };
      D.modes[j + 1] = {a: G.a, b: G.b, ua: ua.map(mul), ub: ub.map(mul), kind: G.kind};
      var svg = document.querySelector('svg.mode-svg[data-mode="' + (j + 1) + '"]'), cap = svg && svg.parentNode.querySelector('figcaption');
      if (cap) cap.textContent = 'mode ' + (j + 1) + ': p = ' + w[n - 1 - j].toPrecision(4) + ' 1/s (' + (w[n - 1 - j] / (2 * Math.PI)).toPrecision(4) + ' Hz), live';
    }
  }
  function redraw() {
    var t = [performance.now()];
    drawModes(); t.push(performance.now());
    drawBode(); t.push(performance.now());
    drawTrans(); t.push(performance.now());
    api.lastTimings = {modes: t[1] - t[0], bode: t[2] - t[1], transmissibility: t[3] - t[2]};
  }
  function showError(msg) { var e = el('live-error'); e.hidden = !msg; e.textContent = msg || ''; }
  function values() { return S.map(function (s, k) { return parseFloat(el('live-n' + k).value); }); }
  function apply(p, touched) {
    var t0 = performance.now(), r = build(p, touched);
    showError(r.error);
    if (!r.error) redraw();
    api.lastUpdateMs = performance.now() - t0;
    el('live-time').textContent = 'rebuilt and redrawn in ' + api.lastUpdateMs.toFixed(1) + ' ms';
    return r;
  }
  function setInputs(p) { p.forEach(function (v, k) { el('live-n' + k).value = String(v); el('live-s' + k).value = Math.max(0, Math.min(1000, pos(k, v))); }); }

  api.parameters = function () { return S.map(function (s, k) { return Object.assign({value: cur[k]}, s); }); };
  /* the file's values with those given: the result depends on the argument alone */
  api.rebuild = function (given) {
    var p = api.start.slice(), touched = [];
    for (var key in given) {
      var ks = [];
      S.forEach(function (s, k) { if (s.name === key || s.parameter === key) ks.push(k); });
      if (!ks.length) return {error: key + ': unknown live parameter; expected one of ' + S.map(function (s) { return s.name; }).join(', ')};
      var v = [].concat(given[key]);
      if (v.length !== 1 && v.length !== ks.length) return {error: key + ': expected 1 or ' + ks.length + ' values, got ' + v.length};
      ks.forEach(function (k, i) { p[k] = Number(v.length === 1 ? v[0] : v[i]); touched.push(k); });
    }
    setInputs(p);
    return apply(p, touched);
  };
  api.state = function () {
    return {eigenpulsations: modal.eigenpulsations.slice(), shapes: modal.shapes.map(function (s) { return s.slice(); }),
            values: Object.fromEntries(S.map(function (s, k) { return [s.name, cur[k]]; }))};
  };
  api.frf = frf;
  api.transmissibility = transmissibility;
  api.reset = function () { setInputs(api.start); return apply(api.start.slice()); };

  api.ready = WebAssembly.instantiate(b64(L.wasm), {}).then(function (res) {
    ex = res.instance.exports;
    ex._initialize();
    var tape = b64(L.tape), ptr = ex.vm_alloc(tape.length);
    new Uint8Array(ex.memory.buffer, ptr, tape.length).set(tape);
    if (ex.vm_load(ptr, tape.length) !== 1) throw new Error('live model: ' + cstr(ex.vm_error()));
    n = ex.vm_n(); nu = ex.vm_nu(); ny = ex.vm_ny();
    api.start = Array.from(f64(ex.vm_params(), NP));
    cur = api.start.slice();
    var r = build(api.start);
    if (r.error) throw new Error(r.error);
    api.startOmega = modal.eigenpulsations.slice();
    var ws = grid(modal.eigenpulsations);
    startCurve = {ws: ws, h: frfRaw(ws)};
    var first = L.default_pairs[0];
    el('live-channel').value = String(L.pairs.findIndex(function (p) { return p[0] === first[0] && p[1] === first[1]; }));
    el('live-channel').addEventListener('change', drawBode);
    S.forEach(function (s, k) {
      el('live-s' + k).addEventListener('input', function () { var p = values(); p[k] = val(k, +this.value); el('live-n' + k).value = +p[k].toPrecision(6); p[k] = parseFloat(el('live-n' + k).value); apply(p, [k]); });
      el('live-n' + k).addEventListener('change', function () { var p = values(); el('live-s' + k).value = Math.max(0, Math.min(1000, pos(k, p[k]))); apply(p, [k]); });
    });
    el('live-reset').addEventListener('click', function () { setInputs(api.start); apply(api.start.slice()); });
    setInputs(api.start);
    apply(api.start.slice());
    api.loaded = true;
  }).catch(function (e) { showError(String(e && e.message || e)); throw e; });
})();
