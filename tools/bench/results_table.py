#!/usr/bin/env python3
"""docs/results.md from one `make bench` run (tools/run_bench.sh).

  results_table.py BENCH_DIR OUT.md

Reads BENCH_DIR/run.json (the run's commit, machine, load, which benchmarks
ran) and the JSON each benchmark wrote in that run; a JSON file older than the
run's start is not used (its row says "not run"), so no figure of another run
can reach the table. Writes OUT.md atomically (a temporary beside it, then
rename). Changes nothing of what the benchmarks measure.
"""
import datetime
import json
import os
import sys
import tempfile


def fmt(x, unit='', digits=3):
    if x is None:
        return '—'
    if isinstance(x, (int, float)):
        if isinstance(x, float):
            x = float(f'{x:.{digits}g}')
            if x == int(x) and abs(x) >= 1:
                x = int(x)
        return f'{x:,}'.replace(',', ' ') + (f' {unit}' if unit else '')
    return str(x)


def main():
    if len(sys.argv) != 3:
        sys.exit('usage: results_table.py BENCH_DIR OUT.md')
    bench_dir, out = sys.argv[1], sys.argv[2]
    try:
        with open(os.path.join(bench_dir, 'run.json')) as f:
            run = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f'results_table: {bench_dir}/run.json: {e} (run `make bench` first)')
    started = datetime.datetime.strptime(run['started'], '%Y-%m-%dT%H:%M:%SZ').replace(
        tzinfo=datetime.timezone.utc).timestamp()
    exits = {r['bench']: r['exit'] for r in run.get('runs', [])}

    def load(name):
        path = os.path.join(bench_dir, name)
        try:
            if os.path.getmtime(path) < started - 1:
                return None
            with open(path) as f:
                return json.load(f)
        except (OSError, ValueError):
            return None

    rows = []  # (what, figure, baseline, target, bench)

    def not_run(what, bench):
        rc = exits.get(bench)
        why = 'not run' if rc is None else f'no figure (exit {rc})'
        rows.append((what, why, '', '', bench))

    # edge detector
    d = load('detector.json')
    if d:
        for r in d.get('results', []):
            rows.append((f"edge detector, {r['frame']}, {r['markers']} markers, per frame",
                         fmt(r['vsn_us'], 'µs'),
                         f"memcpy {fmt(r['memcpy_us'], 'µs')}; OpenCV contours {fmt(r['opencv_contours_us'], 'µs')}; "
                         f"OpenCV CC-stats {fmt(r['opencv_ccstats_us'], 'µs')}; scalar skip {fmt(r['vsn_scalar_us'], 'µs')}",
                         f"≤ {fmt(r['target_us'], 'µs')}" if r.get('target_us') else '', 'detector_bench'))
    else:
        not_run('edge detector, per frame', 'detector_bench')
    # simulator
    d = load('sim.json')
    if d:
        for r in d.get('results', []):
            rows.append((f"vsnsim Simulate, {r['scene']} ({fmt(r['blobs'])} blobs)",
                         f"{fmt(r['simulate_s'], 's')}, {fmt(r['ns_per_projection'], 'ns')}/projection"
                         + (f"; LCM log written at {fmt(r['log_MB_per_s'], 'MB/s')}" if r.get('log_MB_per_s') else ''),
                         f"OpenCV fisheye projection alone {fmt(r['opencv_ns_per_projection'], 'ns')}/point", '', 'sim_bench'))
    else:
        not_run('vsnsim Simulate', 'sim_bench')
    # capture
    d = load('capture.json')
    if d:
        for r in d.get('rows', []):
            rows.append((f"capture from a log, {r['scene']} ({fmt(r['messages'])} messages)",
                         f"{fmt(r['full_capture'])} msg/s full capture ({fmt(r['realtime_factor'])}× real time); "
                         f"{fmt(r['validate'])} validation, {fmt(r['sync'])} + sync",
                         f"read + check + decode {fmt(r['baseline_decode'])} msg/s", '', 'capture_bench'))
    else:
        not_run('capture from a log', 'capture_bench')
    # calibrate
    d = load('calibrate_speed.json')
    if d:
        st = ', '.join(f'{k} {fmt(v, "s")}' for k, v in d.get('stages_s', {}).items())
        rows.append((f"vsncal calibrate, paper8 {d['paper8_frames']} frames",
                     f"{fmt(d['total_s'], 's')}, {fmt(d['peak_mb'], 'MB')}; centre error {fmt(d['centre_rms_error_mm'], 'mm')} RMS"
                     + (f" (stages: {st})" if st else ''),
                     f"Ceres BA {fmt(d['baseline_ceres_ba']['total_s'], 's')} ({fmt(d['baseline_ceres_ba']['centre_rms_error_mm'], 'mm')}); "
                     f"--no-partial {fmt(d['baseline_no_partial']['total_s'], 's')} ({fmt(d['baseline_no_partial']['centre_rms_error_mm'], 'mm')})",
                     f"< {fmt(d['target_s'], 's')}", 'calibrate_bench.sh'))
    else:
        not_run('vsncal calibrate, paper8', 'calibrate_bench.sh')
    d = load('calibrate_noise.json')
    if d and d.get('sweep'):
        by = {}
        for r in d['sweep']:
            by.setdefault(r['sigma'], []).append(r)
        for s, rs in sorted(by.items()):
            ratio = [r['rms_coord_px'] / r['ml_rms_coord_px'] for r in rs if r.get('ml_rms_coord_px')]
            e2 = sum(r['centre_rms_error_mm'] ** 2 for r in rs if r.get('centre_rms_error_mm') is not None)
            c2 = sum(r['crb_rms_mm'] ** 2 for r in rs if r.get('crb_rms_mm'))
            if not ratio or not c2:  # noise-free: no ML value, no bound
                errs = [r['centre_rms_error_mm'] for r in rs if r.get('centre_rms_error_mm') is not None]
                rows.append((f"calibrate noise sweep, {d['scene']}, noise-free ({len(rs)} seeds)",
                             f"centre error ≤ {fmt(max(errs) if errs else None, 'mm')}; RMS ≤ {fmt(max(r['rms_coord_px'] for r in rs), 'px')}",
                             '', '', 'calibrate_bench.sh'))
                continue
            rows.append((f"calibrate noise sweep, {d['scene']}, σ {s} px ({len(rs)} seeds)",
                         f"RMS / ML {min(ratio):.3f}–{max(ratio):.3f}; centre error / CRB {(e2 / c2) ** 0.5:.2f} pooled",
                         'the ML value σ√(1 − p/n) and the Cramér-Rao bound of the same data', '', 'calibrate_bench.sh'))
    else:
        not_run('calibrate noise sweep', 'calibrate_bench.sh')
    d = load('calibrate_scale.json')
    if d and d.get('runs'):
        for r in d['runs']:
            big = r['cameras'] == 64
            rows.append((f"calibrate scaling, random {r['cameras']} × {r['frames']}",
                         f"{fmt(r['total_s'], 's')}, {fmt(r['peak_mb'], 'MB')}", '',
                         f"< {d['targets']['64x50000_s']} s, < {d['targets']['64x50000_mb']} MB" if big else '',
                         'calibrate_bench.sh'))
    else:
        not_run('calibrate scaling', 'calibrate_bench.sh')
    # pairwise
    d = load('pairwise.json')
    if d:
        for r in d.get('results', []):
            rows.append((f"pairwise stage, {r['scene']}",
                         f"{fmt(r['seconds'], 's')} wall, {fmt(r['cpu_seconds'], 's')} CPU; {r['pairs_tried']} of {r['cameras'] * (r['cameras'] - 1) // 2} pairs tried, {r['pairs_ok']} ok",
                         f"every pair on all frames {fmt(r['baseline_seconds'], 's')} wall, {r['baseline_pairs_ok']} ok", '', 'pairwise_bench'))
    else:
        not_run('pairwise stage', 'pairwise_bench')
    # global BA back ends
    d = load('bundle.json')
    if d and d.get('results'):
        by = {}
        for r in d['results']:
            by.setdefault(r['scene'], {})[r['solver']] = r
        for scene, rs in by.items():
            lm = rs.get('bundle_lm')
            if not lm:
                continue
            others = []
            for name, label in (('ceres_sparse_schur', 'SPARSE_SCHUR'), ('ceres_dense_schur', 'DENSE_SCHUR'),
                                ('ceres_iterative_schur_jacobi', 'ITERATIVE_SCHUR + SCHUR_JACOBI')):
                r = rs.get(name)
                if r:
                    others.append(f"{label} {fmt(r['seconds'], 's')} ({r['iterations']} it, "
                                  f"{fmt(r['seconds'] / lm['seconds'] if lm['seconds'] > 0 else None)}×, "
                                  f"centres {fmt(r['max_centre_diff_m'] * 1e3, 'mm')} apart)")
            rows.append((f"global BA, {scene} ({lm['cameras']} cameras, {fmt(lm['frames'])} frames, "
                         f"{fmt(lm['observations'])} observations), from a perturbed start",
                         f"bundle_lm {fmt(lm['seconds'], 's')} ({lm['iterations']} it)",
                         'Ceres: ' + '; '.join(others), '', 'bundle_bench'))
    else:
        not_run('global BA, bundle_lm against Ceres', 'bundle_bench')
    # track
    d = load('track.json')
    if d:
        rows.append((f"track latency, {d['cameras']} cameras × {d['markers']} markers, message → published frame",
                     f"median {fmt(d['latency_median_us'], 'µs')}, p99 {fmt(d['latency_p99_us'], 'µs')} (best of {d['runs']}); raw p99 {fmt(d['raw_latency_p99_us'], 'µs')}",
                     f"validate + decode {fmt(d['baseline_decode_median_us'], 'µs')}",
                     f"median < {fmt(d['target_median_us'] / 1000)} ms, p99 < {fmt(d['target_p99_us'] / 1000)} ms", 'track_bench'))
        rows.append(('track latency with monitor and refinement, message → processing done',
                     f"median {fmt(d['monitor_done_median_us'], 'µs')}, p99 {fmt(d['monitor_done_p99_us'], 'µs')}; {d['monitor_state_changes']} state changes",
                     '', 'median < 1 ms, p99 < 5 ms', 'track_bench'))
    else:
        not_run('track latency', 'track_bench')
    d = load('bodies.json')
    if d:
        rows.append((f"track --bodies latency, {d['cameras']} cameras, {d['bodies']} bodies × {d['markers_per_body']} markers",
                     f"median {fmt(d['latency_median_us'], 'µs')}, p99 {fmt(d['latency_p99_us'], 'µs')} (best of {d['runs']})",
                     f"markers only {fmt(d['markers_only_latency_median_us'], 'µs')} / {fmt(d['markers_only_latency_p99_us'], 'µs')}",
                     'median < 1 ms, p99 < 5 ms', 'body_bench'))
    else:
        not_run('track --bodies latency', 'body_bench')
    d = load('console.json')
    if d:
        c = d.get('capture_fps', {})
        rows.append((f"capture with the live page, {d.get('capture_frames')} frames × 8 cameras",
                     f"--http, no client {fmt(c.get('http_no_client'))} frames/s; 5 SSE clients {fmt(c.get('http_5_sse_clients'))}",
                     f"without --http {fmt(c.get('without_http'))} frames/s", '', 'console_bench.sh'))
        t = d.get('track_latency', {})
        if isinstance(t.get('no_client'), dict):
            rows.append(('track latency with the live page, 100 Hz × 8 cameras, one body',
                         f"5 SSE clients: mean {fmt(t['5_sse_clients'].get('mean_ms'), 'ms')}, worst window {fmt(t['5_sse_clients'].get('max_ms'), 'ms')}",
                         f"no client: mean {fmt(t['no_client'].get('mean_ms'), 'ms')}, worst window {fmt(t['no_client'].get('max_ms'), 'ms')}", '', 'console_bench.sh'))
    else:
        not_run('capture and tracking with the live page', 'console_bench.sh')

    machine = f"{run['nproc']} × {run['cpu']}, load {run['loadavg_start'].split()[0]} → {run['loadavg_end'].split()[0]}"
    date = run['started'][:10]
    lines = [
        '# Measured results',
        '',
        '<!-- Generated by `make bench` (tools/bench/results_table.py from build/bench/*.json);',
        '     do not edit by hand. -->',
        '',
        f"One `make bench` run: commit `{run['commit']}`, {run['nproc']} cores ({run['cpu']}), load average "
        f"{run['loadavg_start']} at the start and {run['loadavg_end']} at the end, {run['started']} to {run['finished']}. "
        'Timings move with the machine\'s load; each baseline was measured in the same run. '
        'The methods: [edge.md](edge.md), [simulator.md](simulator.md), [capture.md](capture.md), '
        '[calibrate.md](calibrate.md), [track.md](track.md), [bodies.md](bodies.md), [console.md](console.md). '
        'Accuracy figures asserted by the tests are in those files.',
        '',
        '| what | figure | baseline (same run) | target | bench | commit | machine | date |',
        '|---|---|---|---|---|---|---|---|',
    ]
    for what, fig, base, target, bench in rows:
        cells = [what, fig, base, target, f'`{bench}`', f"`{run['commit']}`", machine, date]
        lines.append('| ' + ' | '.join(c.replace('|', '\\|') for c in cells) + ' |')
    text = '\n'.join(lines) + '\n'
    d = os.path.dirname(os.path.abspath(out))
    fd, tmp = tempfile.mkstemp(prefix='.' + os.path.basename(out) + '.', suffix='.partial', dir=d)
    try:
        with os.fdopen(fd, 'w') as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    except BaseException:
        os.unlink(tmp)
        raise
    print(f'results_table: wrote {out} ({len(rows)} rows)')


if __name__ == '__main__':
    main()
