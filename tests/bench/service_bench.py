#!/usr/bin/env python3
"""qdstard under load, and what the service costs over `qdstard run`.

  service_bench.py QDSTARD QDSTAR WORK [--load-seconds 60] [--clients 20] [--overhead] [--secure] [--write-docs]

--load-seconds: CLIENTS concurrent clients, each looping submit (a small shock tube), watch to the
    end and list, for that long. Checks that every job submitted is accounted for (COMPLETED at the
    end), that no watch stream got stuck (each ends within its timeout), and reports the latency of
    each call (the CLI's wall time, process start included). Exits 1 on a failed check.
--overhead: the same collision scene (about 20 s) with `qdstard run` and through the service (submit
    + watch with progress streaming), three times each, medians compared; then the job's wall time
    with five watchers that never read (their pipes fill up) against none.
--secure: the service also with TLS (deploy/make_certs.sh's test CA) and a user's bearer token, a
    third arm of the overhead runs (interleaved with the other two), and the load test through it.
--write-docs: the results into docs/benchmarks.md (between <!-- service:begin --> and
    <!-- service:end -->) and docs/benchmarks_service.json.
Standard library only.
"""
import argparse
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import threading
import time

ap = argparse.ArgumentParser()
ap.add_argument("qdstard")
ap.add_argument("qdstar")
ap.add_argument("work")
ap.add_argument("--load-seconds", type=float, default=0)
ap.add_argument("--clients", type=int, default=20)
ap.add_argument("--overhead", action="store_true")
ap.add_argument("--repeats", type=int, default=3)
ap.add_argument("--secure", action="store_true")
ap.add_argument("--write-docs", action="store_true")
args = ap.parse_args()
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tests", "e2e"))
from e2e_checks import expect, finish, free_port  # noqa: E402


def start_server(data, *extra, secure=False):
    """The server and the CLI's options that reach it (--server, and with `secure` TLS and a token)."""
    addr = f"127.0.0.1:{free_port()}"
    conn = ["--server", addr]
    if secure:
        certs = os.path.join(args.work, "certs")
        if not os.path.exists(os.path.join(certs, "ca.pem")):
            subprocess.run(["bash", os.path.join(ROOT, "deploy", "make_certs.sh"), certs], check=True, capture_output=True)
        token = subprocess.run([args.qdstard, "user", "add", "bench", "--data", data], capture_output=True, text=True,
                               check=True).stdout.strip()
        extra = (*extra, "--tls-cert", os.path.join(certs, "server.pem"), "--tls-key", os.path.join(certs, "server.key"))
        conn += ["--tls-ca", os.path.join(certs, "ca.pem"), "--token", token]
    log = open(os.path.join(args.work, f"server-{time.time():.0f}.log"), "w")
    proc = subprocess.Popen([args.qdstard, "serve", "--data", data, "--listen", addr, *extra], stdout=log, stderr=subprocess.STDOUT)
    for _ in range(200):
        if subprocess.run([args.qdstar, *conn, "list", "--limit", "1"], capture_output=True).returncode == 0:
            return proc, conn
        time.sleep(0.1)
    raise RuntimeError("server did not start")


def stop_server(proc):
    proc.send_signal(signal.SIGTERM)
    return proc.wait(timeout=120)


def cli(conn, *a, timeout=300):
    t0 = time.time()
    p = subprocess.run([args.qdstar, *conn, *a], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr, time.time() - t0


def timed(cmd):
    """Runs cmd; (rc, stdout, wall [s], CPU [s] of the process, user + system, from its rusage)."""
    t0 = time.time()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    out = p.stdout.read()
    _, status, ru = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, out, time.time() - t0, ru.ru_utime + ru.ru_stime


def server_cpu(pid):
    """(all, engine): CPU seconds of the server so far, and of its threads named qds-worker-* (a job's
    worker and the OpenMP threads it started, which inherit the name). all - engine is the service's."""
    tick = os.sysconf("SC_CLK_TCK")
    def cpu(stat):
        f = stat.rsplit(")", 1)[1].split()
        return (int(f[11]) + int(f[12])) / tick
    total = cpu(open(f"/proc/{pid}/stat").read())
    engine = 0.0
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            if open(f"/proc/{pid}/task/{tid}/comm").read().startswith("qds-worker"):
                engine += cpu(open(f"/proc/{pid}/task/{tid}/stat").read())
        except OSError:
            pass
    return total, engine


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else float("nan")


def load_test(seconds, clients, secure=False):
    data = os.path.join(args.work, "load-data-secure" if secure else "load-data")
    shutil.rmtree(data, ignore_errors=True)
    proc, addr = start_server(data, "--workers", "2", "--threads-per-job", "1", secure=secure)
    lat = {"submit": [], "watch": [], "list": [], "get": []}
    ids, errors, stuck = [], [], []
    lock = threading.Lock()
    deadline = time.time() + seconds

    def client(k):
        n = 0
        while time.time() < deadline:
            scene = {"name": f"load-{k}-{n}", "dimension": 1, "t_end": 0.05,
                     "shock_tube": {"left": {"density": 1, "pressure": 1}, "right": {"density": 0.125, "pressure": 0.1},
                                    "gamma": 1.4, "particles": 200}}
            path = os.path.join(args.work, f"load-{k}.json")
            with open(path, "w") as f:
                json.dump(scene, f)
            rc, out, err, dt = cli(addr, "submit", path, "-o", "json", timeout=60)
            with lock:
                lat["submit"].append(dt)
            if rc != 0:
                with lock:
                    errors.append(f"submit rc={rc} {err.strip()[:200]}")
                continue
            jid = json.loads(out.splitlines()[0])["id"]
            with lock:
                ids.append(jid)
            try:
                rc, out, err, dt = cli(addr, "watch", jid, "-o", "json", timeout=120)
                with lock:
                    lat["watch"].append(dt)
                if rc != 0:
                    with lock:
                        errors.append(f"watch {jid} rc={rc} {err.strip()[:200]}")
            except subprocess.TimeoutExpired:
                with lock:
                    stuck.append(jid)
            rc, out, err, dt = cli(addr, "list", "--limit", "20", "-o", "json", timeout=60)
            with lock:
                lat["list"].append(dt)
                if rc != 0:
                    errors.append(f"list rc={rc} {err.strip()[:200]}")
            n += 1

    threads = [threading.Thread(target=client, args=(k,)) for k in range(clients)]
    t0 = time.time()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.time() - t0
    # Every job accounted for: each submitted id is COMPLETED.
    states = {}
    for jid in ids:
        rc, out, err, dt = cli(addr, "get", jid, "-o", "json", timeout=60)
        lat["get"].append(dt)
        states[jid] = json.loads(out).get("state") if rc == 0 else f"rc={rc}"
    rc = stop_server(proc)
    incomplete = {j: s for j, s in states.items() if s != "COMPLETED"}
    expect(len(ids) > clients, f"load: {len(ids)} jobs submitted by {clients} clients in {wall:.0f} s")
    expect(not incomplete, f"load: every job accounted for and COMPLETED ({len(incomplete)} not: {list(incomplete.items())[:5]})")
    expect(not stuck, f"load: no watch stream stuck ({len(stuck)} timed out)")
    expect(not errors, f"load: no call failed ({len(errors)}: {errors[:3]})")
    expect(rc == 0, f"load: server drained and exited with rc={rc}")
    res = {"clients": clients, "seconds": seconds, "secure": secure, "wall": wall, "jobs": len(ids), "errors": len(errors), "stuck": len(stuck),
           "latency": {k: {"n": len(v), "p50": pct(v, 0.5), "p95": pct(v, 0.95), "max": max(v) if v else None} for k, v in lat.items()}}
    for k, v in res["latency"].items():
        print(f"load{' (TLS + token)' if secure else ''}: {k:6s} n={v['n']:4d} p50={v['p50']:.3f} s p95={v['p95']:.3f} s max={v['max'] or 0:.3f} s")
    return res


COLLISION = {"dimension": 3, "collision": {"target": {"radius": 10000, "material": "basalt", "particles": 3000, "settle": False},
             "impactor": {"radius": 1500, "material": "basalt", "settle": False}, "speed": 3000, "angle_degrees": 45}}


def overhead_test(repeats):
    """Interleaved (run, service[, secure], in a rotating order) so that drifts of the machine hit each alike."""
    res = {"scene": COLLISION, "run": [], "run_cpu": [], "slow_watchers": None}
    for key in ["service"] + (["secure"] if args.secure else []):
        for part in ("", "_job_wall", "_outside", "_client_cpu", "_service_cpu"):
            res[key + part] = []
    data = os.path.join(args.work, "ov-data")
    shutil.rmtree(data, ignore_errors=True)
    proc, addr = start_server(data, "--workers", "1", "--threads-per-job", "2")
    secure = None
    if args.secure:
        shutil.rmtree(data + "-secure", ignore_errors=True)
        secure = start_server(data + "-secure", "--workers", "1", "--threads-per-job", "2", secure=True)
    def arm_run(i):
        path = os.path.join(args.work, f"ov-run-{i}.json")
        with open(path, "w") as f:
            json.dump(dict(COLLISION, name=f"run-{i}"), f)
        rc, _, wall, cpu = timed([args.qdstard, "run", path, "--out-dir", os.path.join(args.work, f"ov-run-{i}"),
                                  "--threads", "2"])
        expect(rc == 0, f"overhead: qdstard run completes (rc={rc})")
        res["run"].append(wall)
        res["run_cpu"].append(cpu)
        print(f"overhead: qdstard run {wall:.2f} s ({cpu:.2f} s CPU)", flush=True)

    def arm_through(key, server, tag):
        """submit --watch through `server` (its process and the CLI's options), with what the service
        spends beyond the job's compute: the wall time outside the job's own wall, the CLI's CPU, and
        the server's CPU outside its worker threads."""
        proc, conn = server
        path = os.path.join(args.work, f"ov-{tag}-{i_of[0]}.json")
        with open(path, "w") as f:
            json.dump(dict(COLLISION, name=f"{tag}-{i_of[0]}"), f)
        before = server_cpu(proc.pid)
        rc, out, wall, client_cpu = timed([args.qdstar, *conn, "submit", path, "--watch", "-o", "json"])
        expect(rc == 0, f"overhead: the job through the service ({tag}) completes (rc={rc})")
        jid = json.loads(out.splitlines()[0])["id"]
        j = json.loads(cli(conn, "get", jid, "-o", "json")[1])
        after = server_cpu(proc.pid)
        job_wall = j.get("wall_seconds")
        service_cpu = (after[0] - after[1]) - (before[0] - before[1])
        res[key].append(wall)
        res[key + "_job_wall"].append(job_wall)
        res[key + "_outside"].append(wall - job_wall)
        res[key + "_client_cpu"].append(client_cpu)
        res[key + "_service_cpu"].append(service_cpu)
        print(f"overhead: {tag} submit + watch {wall:.2f} s (job wall {job_wall:.2f} s, outside it {wall - job_wall:.3f} s; "
              f"CPU: CLI {client_cpu:.3f} s, server outside the job {service_cpu:.3f} s), {len(out.splitlines())} progress lines",
              flush=True)

    i_of = [0]
    def arm_service(i):
        i_of[0] = i
        arm_through("service", (proc, addr), "svc")

    def arm_secure(i):
        i_of[0] = i
        arm_through("secure", secure, "tls")

    # The arms in a rotating order (ABC, BCA, CAB, ...): a drift of the machine within a round hits
    # each arm alike.
    arms = [arm_run, arm_service] + ([arm_secure] if secure else [])
    for i in range(repeats):
        for k in range(len(arms)):
            arms[(i + k) % len(arms)](i)
    # Five watchers that never read their output: their pipes fill, their streams stall.
    walls = []
    for i in range(repeats):
        path = os.path.join(args.work, f"ov-slow-{i}.json")
        with open(path, "w") as f:
            json.dump(dict(COLLISION, name=f"slow-watchers-{i}"), f)
        rc, out, err, _ = cli(addr, "submit", path, "-o", "json")
        jid = json.loads(out.splitlines()[0])["id"]
        sleepers = [subprocess.Popen([args.qdstar, *addr, "watch", jid, "-o", "json"], stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL) for _ in range(5)]
        # Waited for by one watcher that reads, as the baseline jobs are (polling with `get` would
        # cost CPU of its own).
        cli(addr, "watch", jid, "-o", "json", timeout=900)
        j = json.loads(cli(addr, "get", jid, "-o", "json")[1])
        for p in sleepers:
            p.kill()
            p.wait()
        walls.append(j.get("wall_seconds") if j.get("state") == "COMPLETED" else float("inf"))
        print(f"slow watchers: job wall {walls[-1]:.2f} s ({j.get('state')})", flush=True)
    res["slow_watchers"] = {"state": "COMPLETED" if all(w < float("inf") for w in walls) else "FAILED",
                            "job_wall": statistics.median(walls), "walls": walls}
    stop_server(proc)
    r, s = statistics.median(res["run"]), statistics.median(res["service"])
    res["overhead"] = s / r - 1
    # What the service spends beyond the job's compute, per job: the wall time outside the job's own
    # wall (submit, queue, the last write, the stream's end) plus the CPU of the CLI and of the server
    # outside its worker threads, as if each of those CPU seconds delayed the compute by as much (an
    # upper bound). Medians; a quantity of tens of milliseconds with little of the compute's noise.
    for key in ["service"] + (["secure"] if secure else []):
        parts = {p: statistics.median(res[key + "_" + p]) for p in ("outside", "client_cpu", "service_cpu")}
        res[key + "_cost"] = dict(parts, total=sum(parts.values()), fraction=sum(parts.values()) / r)
        print(f"overhead: {key}: beyond the compute {parts['outside']:.3f} s outside the job + {parts['client_cpu']:.3f} s "
              f"CLI CPU + {parts['service_cpu']:.3f} s server CPU = {sum(parts.values()):.3f} s, "
              f"{100 * sum(parts.values()) / r:.2f}% of qdstard run's {r:.2f} s", flush=True)
    if secure:
        stop_server(secure[0])
        t = statistics.median(res["secure"])
        res["secure_overhead"] = t / r - 1
        res["secure_vs_plaintext"] = t / s - 1
        cost = res["secure_cost"]
        # The whole walls, at the noise-proof bound they always had (the 2% is the split's below).
        expect(res["secure_overhead"] < 0.05,
               f"overhead with TLS and a token: {t:.2f} s against run {r:.2f} s: {100 * res['secure_overhead']:+.1f}% (< 5%)")
        expect(cost["fraction"] < 0.02,
               f"overhead with TLS and a token: {cost['total']:.3f} s per job beyond the compute, "
               f"{100 * cost['fraction']:.2f}% of qdstard run's wall (< 2%); "
               f"{cost['total'] - res['service_cost']['total']:+.3f} s against plaintext without a token "
               f"(walls: {t:.2f} s, {100 * res['secure_vs_plaintext']:+.1f}% against plaintext, "
               f"{100 * res['secure_overhead']:+.1f}% against run, within this machine's noise)")
    base = statistics.median(res["service_job_wall"])
    res["slow_watchers"]["slowdown"] = res["slow_watchers"]["job_wall"] / base - 1
    expect(res["overhead"] < 0.05, f"overhead: service {s:.2f} s against run {r:.2f} s: {100 * res['overhead']:+.1f}% (< 5%)")
    expect(res["slow_watchers"]["state"] == "COMPLETED" and res["slow_watchers"]["slowdown"] < 0.05,
           f"slow watchers: job wall {res['slow_watchers']['job_wall']:.2f} s with five stalled watchers against "
           f"{base:.2f} s ({100 * res['slow_watchers']['slowdown']:+.1f}%)")
    return res


def write_docs(load, over, load_secure=None):
    out = {"load": load, "overhead": over, "load_secure": load_secure}
    with open(os.path.join(ROOT, "docs", "benchmarks_service.json"), "w") as f:
        json.dump(out, f, indent=1)
    L = ["<!-- service:begin -->", "## The service (qdstard serve)", "",
         "Measured by `python3 tests/bench/service_bench.py build/server/qdstard build/client/qdstar /tmp/svc "
         "--load-seconds 60 --overhead --secure --write-docs` on this 2-core VM (Release).", ""]
    if over:
        r, s = statistics.median(over["run"]), statistics.median(over["service"])
        L += ["**Overhead** (the same 3,000-particle collision, unsettled lattices, 2 threads; medians of "
              f"{len(over['run'])}):", "",
              "| path | wall [s] |", "|---|---|",
              f"| `qdstard run` | {r:.2f} |",
              f"| `qdstar submit --watch` through qdstard (progress streamed) | {s:.2f} |",
              f"| the job's own wall time in the service | {statistics.median(over['service_job_wall']):.2f} |"]
        if over.get("secure"):
            L += [f"| `qdstar submit --watch` over TLS with a user's token | {statistics.median(over['secure']):.2f} |"]
        L += ["",
              f"The service adds {100 * over['overhead']:+.1f}% (target < 5%). With five watchers that never read "
              f"(their streams stall on full pipes) the job took {over['slow_watchers']['job_wall']:.2f} s "
              f"({100 * over['slow_watchers']['slowdown']:+.1f}% against the median job wall above).", ""]
        if over.get("secure"):
            L += [f"Over TLS with a user's token the job took {100 * over['secure_vs_plaintext']:+.1f}% against plaintext "
                  f"without one, {100 * over['secure_overhead']:+.1f}% against `qdstard run` (target < 2%).", ""]
    if load:
        L += [f"**Load**: {load['clients']} concurrent clients for {load['seconds']:.0f} s, each looping `submit` (a "
              "200-particle shock tube), `watch` to the end and `list`; 2 workers. "
              f"{load['jobs']} jobs, all COMPLETED; {load['errors']} failed calls; {load['stuck']} stuck streams. "
              "Latency is the CLI's wall time per call, process start included. `get`, run after the load ended, is the cost of one call on an idle machine; during the load the 2 cores are shared by 20 clients and 2 running jobs, which is most of the submit and list latency:", "",
              "| call | n | p50 [s] | p95 [s] | max [s] |", "|---|---|---|---|---|"]
        for k, v in load["latency"].items():
            L.append(f"| {k} | {v['n']} | {v['p50']:.3f} | {v['p95']:.3f} | {v['max'] or 0:.3f} |")
        if load_secure:
            L += ["", f"The same load over TLS with a user's token (each CLI call a new TLS connection, and the token "
                  f"checked against the store): {load_secure['jobs']} jobs, {load_secure['errors']} failed calls, "
                  f"{load_secure['stuck']} stuck streams.", "", "| call | n | p50 [s] | p95 [s] | max [s] |", "|---|---|---|---|---|"]
            for k, v in load_secure["latency"].items():
                L.append(f"| {k} | {v['n']} | {v['p50']:.3f} | {v['p95']:.3f} | {v['max'] or 0:.3f} |")
        L += ["", "`watch` includes the job's time in the queue and its run: it measures throughput, not the API."]
    L.append("<!-- service:end -->")
    path = os.path.join(ROOT, "docs", "benchmarks.md")
    text = open(path).read()
    block = "\n".join(L)
    if "<!-- service:begin -->" in text:
        a, rest = text.split("<!-- service:begin -->", 1)
        b = rest.split("<!-- service:end -->", 1)[1]
        text = a + block + b
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    open(path, "w").write(text)


os.makedirs(args.work, exist_ok=True)
load = load_test(args.load_seconds, args.clients) if args.load_seconds > 0 else None
load_secure = load_test(args.load_seconds, args.clients, secure=True) if args.load_seconds > 0 and args.secure else None
over = overhead_test(args.repeats) if args.overhead else None
if args.write_docs:
    write_docs(load, over, load_secure)
finish()
