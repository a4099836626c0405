// The live view's page (docs/live_view.md): scopes and an operator panel for a running run
// (`ipamacs run --serve`: GET /api/status, then the Server-Sent Events of /events), or the
// files of a finished one (`ipamacs view`: GET /api/status lists them, /files/NAME serves
// them). Plots are dygraphs (the system's libjs-dygraphs). No framework, no build step.
'use strict';

(function () {
  const params = new URLSearchParams(location.search);
  const token = params.get('token');
  const withToken = (url) => token ? url + (url.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(token) : url;
  const $ = (id) => document.getElementById(id);
  // Okabe–Ito, as the PNG plots (app/plot.cpp).
  const COLORS = ['#0072B2', '#D55E00', '#009E73', '#CC79A7', '#E69F00', '#56B4E9', '#000000', '#F0E442'];
  const MODE = ['abs', 'formula', 'force'];
  const AXES = ['X', 'Y', 'Z'];

  // What the browser test and the benchmark read (tests/browser/live_view_test.py).
  const stats = window.ipamacsStats = {
    mode: null, state: 'connecting', batches: 0, rows: 0, lost: 0, latencies_ms: [],
    first_data_ms: null, ended: null, events: 0, stop_response: null,
  };

  function message(text, error) {
    const m = $('message');
    m.hidden = !text;
    m.textContent = text || '';
    m.classList.toggle('error', !!error);
  }

  function setState(text, cls) {
    const b = $('state');
    b.textContent = text;
    b.className = 'badge ' + (cls || '');
    stats.state = text;
  }

  function fmt(v, digits) {
    return (v === null || v === undefined || !isFinite(v)) ? '–' : Number(v).toFixed(digits);
  }

  function median(a) {
    if (!a.length) return NaN;
    const s = a.slice().sort((x, y) => x - y);
    return s[Math.floor(s.length / 2)];
  }

  if (typeof Dygraph === 'undefined') {
    message('dygraphs did not load (GET /lib/dygraph.min.js): install libjs-dygraphs or set IPAMACS_DYGRAPHS_DIR; ' +
            'the panel works without the scopes.', true);
  }

  // ---- scopes -------------------------------------------------------------------------

  // A scope: a titled dygraph over rows [t, series…] (null: a gap).
  function makeScope(parent, title, labels, opts) {
    const box = document.createElement('div');
    box.className = 'scope' + (opts && opts.residual ? ' residual' : '');
    const h = document.createElement('h3');
    h.textContent = title;
    const legend = document.createElement('div');
    legend.className = 'legend';
    const plot = document.createElement('div');
    plot.className = 'plot';
    box.append(h, legend, plot);
    parent.append(box);
    const scope = { box, plot, labels, graph: null, data: [] };
    scope.draw = function (data, range) {
      scope.data = data;
      if (typeof Dygraph === 'undefined' || !data.length) return;
      const o = {
        file: data, labels: labels, colors: COLORS.slice(0, labels.length - 1),
        connectSeparatedPoints: false, legend: 'always', labelsSeparateLines: false,
        labelsDiv: legend, xlabel: (opts && opts.xlabel) || 'time [s]',
        ylabel: (opts && opts.ylabel) || '', strokeWidth: 1.3, animatedZooms: false,
        axes: { y: { axisLabelWidth: 64, axisLabelFormatter: (v) => String(Number(v.toPrecision(4))) } },
      };
      if (opts && opts.series) o.series = opts.series;
      if (opts && opts.y2label) o.y2label = opts.y2label;
      if (range) o.dateWindow = range;
      if (!scope.graph) {
        scope.graph = new Dygraph(plot, data, o);
      } else {
        scope.graph.updateOptions(o);
      }
    };
    scope.autoscale = function () {
      if (scope.graph) scope.graph.updateOptions({ dateWindow: null, valueRange: null });
    };
    return scope;
  }

  // ---- live run -------------------------------------------------------------------------

  function runMode(status) {
    stats.mode = 'run';
    document.title = 'ipamacs run — live';
    $('title').textContent = 'ipamacs run';
    $('run-panel').hidden = false;
    $('scope-controls').hidden = false;
    $('stop').hidden = false;
    const run = status.run || {};
    const info = [];
    if (run.patterns_file) info.push(run.patterns_file);
    if (run.backend) info.push('on the ' + run.backend);
    if (run.frequency_hz) info.push(run.frequency_hz + ' Hz');
    if (run.log_file) info.push('log ' + run.log_file);
    $('run-info').textContent = info.join(' · ');

    const scopes = $('scopes');
    const pos = makeScope(scopes, 'Positions [mm]: stages and ideal trajectories',
      ['t', 'X', 'Y', 'Z', 'X ideal', 'Y ideal', 'Z ideal'],
      { ylabel: 'position [mm]', series: { 'X ideal': { strokePattern: [4, 3] }, 'Y ideal': { strokePattern: [4, 3] }, 'Z ideal': { strokePattern: [4, 3] } } });
    const force = makeScope(scopes, 'Forces [mN]: measured and reference',
      ['t', 'lateral', 'normal', 'lateral ref', 'normal ref'],
      { ylabel: 'force [mN]', series: { 'lateral ref': { strokePattern: [4, 3] }, 'normal ref': { strokePattern: [4, 3] } } });
    const volts = makeScope(scopes, 'Voltages [V]', ['t', 'X channel', 'Z channel'], { ylabel: 'voltage [V]' });
    const all = [pos, force, volts];

    let fields = status.fields || [];
    let F = {};
    const setFields = (f) => { fields = f; F = {}; f.forEach((n, i) => { F[n] = i; }); };
    setFields(fields);
    const rows = [];          // the rows received, newest last (kept for the longest window)
    const KEEP_S = 120;
    let paused = false;
    let dirty = false;
    let last = null;
    let totalS = run.total_s || NaN;

    // Events of one kind in a row (a clip every period while an axis sits at a limit) are
    // one line that counts them; `key` names the kind (null: never merged).
    let latest = null;
    function addEvent(t, text, cls, key, count) {
      if (key && latest && latest.key === key && t - latest.t_last <= 1.0) {
        latest.count += count;
        latest.t_last = t;
        latest.li.textContent = 't = ' + fmt(latest.t0, 2) + ' … ' + fmt(t, 2) + ' s: ' + latest.count + ' ' + text;
        return;
      }
      const li = document.createElement('li');
      li.textContent = (t === null ? '' : 't = ' + fmt(t, 2) + ' s: ') + (key ? count + ' ' : '') + text;
      if (cls) li.className = cls;
      $('events').prepend(li);
      latest = key ? { key, li, count, t0: t, t_last: t } : null;
      stats.events++;
    }

    function panel(r) {
      const n = r[F.pattern] + 1;
      const count = (run.patterns && run.patterns.length) || '?';
      $('p-pattern').textContent = n + ' of ' + count;
      $('p-modes').textContent = AXES.map((a, i) => a + ' ' + (MODE[r[F['mode_' + a.toLowerCase()]]] || '?')).join(', ');
      $('p-pattern-left').textContent = fmt(r[F.pattern_len] - r[F.pattern_t], 2) + ' s';
      $('p-time').textContent = fmt(r[F.t], 2) + ' s';
      $('p-left').textContent = isFinite(totalS) ? fmt(Math.max(0, totalS - r[F.t]), 1) + ' s' : '–';
      $('p-frames').textContent = r[F.camera_frames];
      const te = AXES.map((a) => {
        const p = r[F[a.toLowerCase()]], i = r[F['ideal_' + a.toLowerCase()]];
        return i === null ? null : a + ' ' + fmt((p - i) * 1e3, 1) + ' µm';
      }).filter((s) => s);
      $('p-tracking').textContent = te.length ? te.join(', ') : '– (force mode)';
      const fe = [['lateral', 'lateral_ref'], ['normal', 'normal_ref']].map(([m, ref]) =>
        r[F[ref]] === null || r[F[m]] === null ? null : m + ' ' + fmt(r[F[m]] - r[F[ref]], 3) + ' mN').filter((s) => s);
      $('p-force-error').textContent = fe.length ? fe.join(', ') : '– (no force feedback)';
      $('p-limits').textContent = r[F.limit_events];
      $('p-overruns').textContent = r[F.overruns];
      const med = median(stats.latencies_ms);
      $('p-latency').textContent = isFinite(med) ? fmt(med, 0) + ' ms (median)' : '–';
    }

    // Events from the cumulative counters: none is lost when rows are thinned or dropped.
    function events(prev, r) {
      const t = r[F.t];
      if (!prev || r[F.pattern] !== prev[F.pattern]) {
        const modes = AXES.map((a) => a + ' ' + (MODE[r[F['mode_' + a.toLowerCase()]]] || '?')).join(', ');
        addEvent(t, 'pattern ' + (r[F.pattern] + 1) + ' started (' + modes + ')');
      }
      if (!prev) return;
      const clips = r[F.limit_events] - prev[F.limit_events];
      if (clips > 0) {
        const what = ['', 'velocity limit', 'travel limit'][r[F.limit_what]] || 'limit';
        const axis = AXES[r[F.limit_axis]] || '';
        addEvent(t, 'command(s) clipped at the ' + axis + ' ' + what, 'warn', 'clip ' + axis + what, clips);
      }
      const missed = r[F.overruns] - prev[F.overruns];
      if (missed > 0) addEvent(t, 'missed deadline(s)', 'warn', 'missed', missed);
    }

    function redraw() {
      dirty = false;
      if (paused || !rows.length) return;
      const w = Number($('window').value);
      const tEnd = rows[rows.length - 1][F.t];
      let from = 0;
      if (w > 0) {
        const t0 = tEnd - w;
        let lo = 0, hi = rows.length - 1;
        while (lo < hi) { const mid = (lo + hi) >> 1; if (rows[mid][F.t] < t0) lo = mid + 1; else hi = mid; }
        from = lo;
      }
      const part = rows.slice(from);
      stats.drawn_t = tEnd;
      stats.draws = (stats.draws || 0) + 1;
      pos.draw(part.map((r) => [r[F.t], r[F.x], r[F.y], r[F.z], r[F.ideal_x], r[F.ideal_y], r[F.ideal_z]]));
      force.draw(part.map((r) => [r[F.t], r[F.lateral], r[F.normal], r[F.lateral_ref], r[F.normal_ref]]));
      volts.draw(part.map((r) => [r[F.t], r[F.volts_x], r[F.volts_z]]));
    }

    function schedule() {
      if (!dirty) { dirty = true; requestAnimationFrame(redraw); }
    }

    $('pause').onclick = () => {
      paused = !paused;
      $('pause').textContent = paused ? 'Resume' : 'Pause';
      if (!paused) schedule();
    };
    $('autoscale').onclick = () => { all.forEach((s) => s.autoscale()); schedule(); };
    $('window').onchange = () => { all.forEach((s) => s.autoscale()); schedule(); };

    $('stop').onclick = async () => {
      $('stop').disabled = true;
      $('stop').textContent = 'Stopping…';
      try {
        const r = await fetch(withToken('api/stop'), { method: 'POST', headers: { 'X-Ipamacs': 'stop' } });
        stats.stop_response = r.status;
        if (!r.ok) {
          const body = await r.json().catch(() => ({}));
          addEvent(null, 'stop refused: ' + (body.why || body.error || r.status), 'warn');
        } else {
          addEvent(last ? last[F.t] : null, 'stop requested from this page: halting all axes', 'fault');
          if (!stats.ended) setState('stopping', 'failed');  // the end may have come first
        }
      } catch (e) {
        stats.stop_response = 'error';
        addEvent(null, 'stop request failed: ' + e, 'fault');
        $('stop').disabled = false;
        $('stop').textContent = 'Stop';
      }
    };

    function ended(result) {
      stats.ended = result;
      $('stop').disabled = true;
      $('stop').textContent = 'Stop';
      const ok = result && result.completed;
      setState(ok ? 'completed' : 'stopped', ok ? 'ended' : 'failed');
      const text = ok ? 'run completed' : 'run stopped: ' + ((result && result.stop_reason) || 'unknown');
      addEvent(last ? last[F.t] : null, text + (result ? ' (exit status ' + result.exit_status + ', log ' +
        result.log_rows + ' rows)' : ''), ok ? '' : 'fault');
      message(text + (result && result.log_file ? ' — log: ' + result.log_file : ''), !ok);
    }

    if (status.state === 'ended' && status.result) {
      ended(status.result);
      return;
    }
    setState(status.state, status.state === 'running' ? 'running' : '');

    const es = new EventSource(withToken('events'));
    let connectedMs = Infinity;
    es.addEventListener('hello', (e) => {
      connectedMs = Date.now();
      const h = JSON.parse(e.data);
      setFields(h.fields);
      if (h.run && h.run.total_s) totalS = h.run.total_s;
      $('conn').textContent = 'live';
    });
    es.addEventListener('rows', (e) => {
      const b = JSON.parse(e.data);
      const now = Date.now();
      stats.batches++;
      stats.lost += b.lost;
      if (b.state === 'running' && stats.state !== 'stopping') setState('running', 'running');
      for (const r of b.rows) {
        if (last && r[F.t] <= last[F.t]) continue;  // a reconnected stream resends its history
        events(last, r);
        last = r;
        rows.push(r);
      }
      if (b.rows.length) {
        stats.rows += b.rows.length;
        if (stats.first_data_ms === null) stats.first_data_ms = performance.now();
        // Every row's age on arrival: its loop time stamp to now (one machine, one clock).
        // Rows from before the page connected (the ring's history) are not latency.
        for (const r of b.rows) if (r[F.wall_ms] >= connectedMs) stats.latencies_ms.push(now - r[F.wall_ms]);
        if (stats.latencies_ms.length > 5000) stats.latencies_ms.splice(0, stats.latencies_ms.length - 5000);
        panel(last);
        const tEnd = last[F.t];
        let drop = 0;
        while (drop < rows.length && rows[drop][F.t] < tEnd - KEEP_S) drop++;
        if (drop) rows.splice(0, drop);
        schedule();
      }
    });
    es.addEventListener('end', (e) => {
      es.close();
      $('conn').textContent = '';
      ended(JSON.parse(e.data));
    });
    es.onerror = () => {
      if (stats.ended) return;
      $('conn').textContent = 'connection lost, retrying…';
    };
  }

  // ---- viewer ------------------------------------------------------------------------------

  // Text table → {meta: [[key, value]], header: [names] | null, rows: [[cells]]}.
  function parseTable(text, name) {
    const lines = text.split(/\r?\n/);
    const meta = [];
    let header = null;
    const rows = [];
    const csv = /\.csv$/i.test(name) || (lines[0] || '').includes(',') && !(lines[0] || '').includes('\t');
    for (const line of lines) {
      if (!line.trim()) continue;
      if (line[0] === '#') {
        const m = /^#\s*([A-Za-z_][\w.-]*):\s(.*)$/.exec(line);
        if (m && !rows.length) { meta.push([m[1], m[2]]); continue; }
        if (!rows.length) header = line.replace(/^#\s*/, '').split(csv ? ',' : /\t|\s{2,}/).map((s) => s.trim());
        continue;
      }
      const cells = csv ? line.split(',') : line.split(/\t|\s+/);
      if (!rows.length && !header && cells.some((c) => c !== '' && isNaN(Number(c)))) {
        header = cells.map((s) => s.trim());
        continue;
      }
      rows.push(cells.map((c) => c.trim()));
    }
    return { meta, header, rows };
  }

  function metaTable(meta) {
    const div = $('meta');
    div.innerHTML = '';
    if (!meta.length) return;
    const t = document.createElement('table');
    t.className = 'kv small';
    for (const [k, v] of meta) {
      const tr = t.insertRow();
      const th = document.createElement('th');
      th.textContent = k;
      tr.append(th);
      tr.insertCell().textContent = v;
    }
    div.append(t);
  }

  function dataTable(header, rows, limit) {
    const t = document.createElement('table');
    t.className = 'data';
    if (header) {
      const tr = t.createTHead().insertRow();
      for (const h of header) { const th = document.createElement('th'); th.textContent = h; tr.append(th); }
    }
    const body = t.createTBody();
    for (const r of rows.slice(0, limit || rows.length)) {
      const tr = body.insertRow();
      for (const c of r) {
        const td = tr.insertCell();
        td.textContent = c;
        if (c !== '' && isNaN(Number(c))) td.className = 'text';
      }
    }
    return t;
  }

  const num = (c) => (c === '' || c === 'nan' || c === 'NaN') ? null : Number(c);

  // A 9-column log: the scopes of the live view, from the file.
  function showLog(table) {
    const scopes = $('scopes');
    const rows = table.rows.map((r) => r.map(num));
    const pos = makeScope(scopes, 'Positions [mm]', ['t', 'X', 'Y', 'Z'], { ylabel: 'position [mm]' });
    const force = makeScope(scopes, 'Forces [mN]', ['t', 'lateral', 'normal'], { ylabel: 'force [mN]' });
    const volts = makeScope(scopes, 'Voltages [V]', ['t', 'X channel', 'Z channel'], { ylabel: 'voltage [V]' });
    pos.draw(rows.map((r) => [r[0], r[2], r[3], r[4]]));
    force.draw(rows.map((r) => [r[0], r[5], r[6]]));
    volts.draw(rows.map((r) => [r[0], r[7], r[8]]));
    const frames = rows.reduce((s, r) => s + (r[1] ? 1 : 0), 0);
    const t = rows.length ? rows[rows.length - 1][0] : 0;
    const p = document.createElement('p');
    p.className = 'muted';
    p.textContent = rows.length + ' rows, ' + fmt(t, 3) + ' s, ' + frames + ' camera frames';
    $('body').append(p);
  }

  // Any numeric table with a header: column 1 on x; measured/model columns in one scope, the
  // residual columns in a scope below it (plot data of fit motor, fit arx, fit rig, tune, …).
  function showNumeric(table, name) {
    const header = table.header || table.rows[0].map((_, i) => 'column ' + (i + 1));
    const rows = table.rows.map((r) => r.map(num));
    const numeric = header.map((_, i) => rows.every((r) => r[i] === null || isFinite(r[i])));
    const cols = header.map((h, i) => i).filter((i) => i > 0 && numeric[i]);
    const residual = cols.filter((i) => /resid|error|deviation/i.test(header[i]));
    const main = cols.filter((i) => !residual.includes(i));
    const scopes = $('scopes');
    if (main.length) {
      // Voltage columns on a second axis (a drive's input beside its position).
      const series = {};
      let y2 = false;
      for (const i of main) {
        if (/volt/i.test(header[i]) && main.length > 1) { series[header[i]] = { axis: 'y2' }; y2 = true; }
      }
      const o = { xlabel: header[0], series };
      if (y2) o.y2label = 'voltage';
      makeScope(scopes, name, [header[0]].concat(main.map((i) => header[i])), o)
        .draw(rows.map((r) => [r[0]].concat(main.map((i) => r[i]))));
    }
    if (residual.length) {
      makeScope(scopes, 'residual', [header[0]].concat(residual.map((i) => header[i])), { xlabel: header[0], residual: true })
        .draw(rows.map((r) => [r[0]].concat(residual.map((i) => r[i]))));
    }
  }

  function jsonTable(value, depth) {
    if (value === null || typeof value !== 'object') {
      const span = document.createElement('span');
      span.textContent = typeof value === 'number' ? String(Number(value.toPrecision(8))) : String(value);
      return span;
    }
    if (Array.isArray(value) && value.every((v) => v === null || typeof v !== 'object')) {
      const span = document.createElement('span');
      span.textContent = '[' + value.map((v) => typeof v === 'number' ? String(Number(v.toPrecision(8))) : String(v)).join(', ') + ']';
      return span;
    }
    if (Array.isArray(value) && value.length && value.every((v) => v && typeof v === 'object' && !Array.isArray(v))) {
      const keys = [...new Set(value.flatMap((v) => Object.keys(v)))];
      const rows = value.map((v) => keys.map((k) => {
        const x = v[k];
        return x === null || x === undefined ? '' : typeof x === 'object' ? JSON.stringify(x) : typeof x === 'number' ? String(Number(x.toPrecision(8))) : String(x);
      }));
      return dataTable(keys, rows);
    }
    const t = document.createElement('table');
    t.className = 'kv';
    for (const [k, v] of Object.entries(value)) {
      const tr = t.insertRow();
      const th = document.createElement('th');
      th.textContent = k;
      tr.append(th);
      tr.insertCell().append(depth > 6 ? document.createTextNode(JSON.stringify(v)) : jsonTable(v, depth + 1));
    }
    return t;
  }

  let opening = 0;  // the latest openFile(): an earlier one still loading must not draw
  async function openFile(name) {
    const mine = ++opening;
    for (const li of document.querySelectorAll('#files li')) li.classList.toggle('active', li.dataset.name === name);
    $('scopes').innerHTML = '';
    $('body').innerHTML = '';
    $('meta').innerHTML = '';
    message('');
    const url = withToken('files/' + name.split('/').map(encodeURIComponent).join('/'));
    if (/\.(png|svg)$/i.test(name)) {
      const img = document.createElement('img');
      img.className = 'result';
      img.src = url;
      $('body').append(img);
      return;
    }
    const res = await fetch(url);
    const text = await res.text();
    if (mine !== opening) return;
    if (!res.ok) { message(name + ': ' + res.status + ' ' + text, true); return; }
    if (/\.json$/i.test(name)) {
      let doc;
      try { doc = JSON.parse(text); } catch (e) { message(name + ': not valid JSON: ' + e, true); return; }
      $('body').append(jsonTable(doc, 0));
      return;
    }
    if (/\.(tsv|txt|log|csv|dat)$/i.test(name)) {
      const table = parseTable(text, name);
      metaTable(table.meta);
      const width = table.rows.length ? table.rows[0].length : 0;
      const allNumeric = table.rows.length && table.rows.every((r) => r.every((c) => c === '' || !isNaN(Number(c))));
      if (allNumeric && width === 9 && (!table.header || /time/i.test(table.header[0]) && /camera/i.test(table.header[1] || ''))) {
        showLog(table);
      } else if (allNumeric && width >= 2 && table.rows.length >= 10) {  // a series: plot it
        showNumeric(table, name);
        if (table.rows.length <= 200) $('body').append(dataTable(table.header, table.rows));
      } else {
        $('body').append(dataTable(table.header, table.rows, 2000));
      }
      return;
    }
    const pre = document.createElement('pre');
    pre.textContent = text;
    $('body').append(pre);
  }

  function viewMode(status) {
    stats.mode = 'view';
    document.title = 'ipamacs view — ' + status.path;
    $('title').textContent = 'ipamacs view';
    setState(status.path, 'ended');
    $('files-panel').hidden = false;
    $('files-title').textContent = status.folder ? 'Files of ' + status.path : 'Files';
    const ul = $('files');
    for (const f of status.files) {
      const li = document.createElement('li');
      li.dataset.name = f.name;
      li.textContent = f.name + ' (' + (f.size < 10240 ? f.size + ' B' : Math.round(f.size / 1024) + ' kB') + ')';
      li.onclick = () => openFile(f.name);
      ul.append(li);
    }
    if (!status.files.length) message('nothing to show in ' + status.path);
    else openFile(status.primary || status.files[0].name);
  }

  fetch(withToken('api/status'))
    .then((r) => r.ok ? r.json() : r.text().then((t) => Promise.reject(new Error(r.status + ' ' + t))))
    .then((status) => (status.mode === 'view' ? viewMode : runMode)(status))
    .catch((e) => { setState('no connection', 'failed'); message('cannot reach the ipamacs server: ' + e.message, true); });
})();
