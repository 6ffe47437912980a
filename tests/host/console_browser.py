#!/usr/bin/env python3
"""Drives headless Chromium over the DevTools protocol (--remote-debugging-pipe:
no port, stdlib only) for the live page tests: opens URL, evaluates EXPR every
PERIOD seconds for SECONDS (or until the value has key "done" true) and prints
one JSON object: {"samples": [values...], "requests": [urls], "errors": [console
errors, exceptions, failed loads]}.

usage: console_browser.py CHROMIUM URL EXPR SECONDS [PERIOD [READY_FILE]]
READY_FILE is made once EXPR first gives a value (the page is up and live), so
that the caller can start the data then.
"""
import fcntl
import json
import os
import subprocess
import sys
import tempfile
import threading
import time


def main():
    chromium, url, expr, seconds = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
    period = float(sys.argv[5]) if len(sys.argv) > 5 else 0.25
    ready_file = sys.argv[6] if len(sys.argv) > 6 else None
    to_chrome_r, to_chrome_w = os.pipe()
    from_chrome_r, from_chrome_w = os.pipe()
    # Copies above 4, out of the way of the child's 3 and 4.
    cr = fcntl.fcntl(to_chrome_r, fcntl.F_DUPFD, 10)
    cw = fcntl.fcntl(from_chrome_w, fcntl.F_DUPFD, 10)

    def child():
        os.dup2(cr, 3)
        os.dup2(cw, 4)

    profile = tempfile.mkdtemp(prefix="vsn_console_profile.")
    proc = subprocess.Popen(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-extensions",
         "--disable-default-apps", "--user-data-dir=" + profile, "--remote-debugging-pipe",
         "--window-size=420,900", "about:blank"],
        preexec_fn=child, close_fds=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for fd in (to_chrome_r, from_chrome_w, cr, cw):
        os.close(fd)
    out = os.fdopen(to_chrome_w, "wb", buffering=0)
    inp = os.fdopen(from_chrome_r, "rb", buffering=0)

    lock = threading.Condition()
    replies, events = {}, []

    def reader():
        buf = b""
        while True:
            chunk = inp.read(65536)
            if not chunk:
                break
            buf += chunk
            while b"\0" in buf:
                msg, buf = buf.split(b"\0", 1)
                m = json.loads(msg)
                with lock:
                    if "id" in m:
                        replies[m["id"]] = m
                    else:
                        events.append(m)
                    lock.notify_all()

    threading.Thread(target=reader, daemon=True).start()
    next_id = [0]

    def call(method, params=None, session=None, timeout=20):
        next_id[0] += 1
        i = next_id[0]
        m = {"id": i, "method": method, "params": params or {}}
        if session:
            m["sessionId"] = session
        out.write(json.dumps(m).encode() + b"\0")
        with lock:
            if not lock.wait_for(lambda: i in replies, timeout):
                raise RuntimeError("no reply to " + method)
            r = replies.pop(i)
        if "error" in r:
            raise RuntimeError(method + ": " + json.dumps(r["error"]))
        return r.get("result", {})

    result = {"samples": [], "requests": [], "errors": []}
    try:
        target = call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime", "Log", "Network", "Page"):
            call(domain + ".enable", session=session)
        call("Page.navigate", {"url": url}, session=session)
        t_end = time.time() + seconds
        while time.time() < t_end:
            time.sleep(period)
            r = call("Runtime.evaluate", {"expression": expr, "returnByValue": True}, session=session)
            v = r.get("result", {}).get("value")
            if v is None and not result["samples"] and time.time() < t_end - seconds / 2:
                continue  # not loaded yet
            result["samples"].append(v)
            if ready_file and v is not None and not os.path.exists(ready_file):
                open(ready_file, "w").close()
            if isinstance(v, dict) and v.get("done"):
                break
    except Exception as e:  # reported, the caller's checks fail on it
        result["errors"].append("driver: %s" % e)
    finally:
        with lock:
            evs = list(events)
        for m in evs:
            method, p = m.get("method"), m.get("params", {})
            if method == "Network.requestWillBeSent":
                result["requests"].append(p["request"]["url"])
            elif method == "Network.loadingFailed" and not p.get("canceled"):
                result["errors"].append("load failed: %s" % p.get("errorText"))
            elif method == "Runtime.exceptionThrown":
                result["errors"].append("exception: %s" % json.dumps(p.get("exceptionDetails"))[:300])
            elif method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "warning", "assert"):
                result["errors"].append("console %s: %s" % (p.get("type"), json.dumps(p.get("args"))[:300]))
            elif method == "Log.entryAdded" and p["entry"].get("level") in ("error", "warning"):
                result["errors"].append("log: %s" % p["entry"].get("text"))
        try:
            call("Browser.close", timeout=5)
        except Exception:
            pass
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        subprocess.run(["rm", "-rf", profile])
    print(json.dumps(result))


if __name__ == "__main__":
    main()
