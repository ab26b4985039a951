#!/usr/bin/python3
"""test_conventions.py PHX TOOLS_DIR DATA_DIR - the phx tool follows the conventions users expect.

  - help: `phx --help` lists every verb; `phx VERB --help`, `-h` and `phx help VERB` exit 0
    and show every option the verb's parser accepts, each value option with its default.
    The options are read from the verb's cli_opt table in TOOLS_DIR/phx.c and cli.c (the
    table the parser is built from), so a new option without help, or help naming an
    option the parser refuses, fails here;
  - --opt=value equals --opt value; unknown options and flags given a value are one line
    naming the option and pointing to `phx VERB --help`, exit 2; --threads has one range;
  - every verb's JSON parses with no key repeated;
  - unwritable outputs (export, every render format) fail with one line naming the path;
  - a missing emission / extinction / scalar array names the grid's arrays and the option;
  - the render defaults: tf over the first point array (else the first cell array, else
    xray), on the GPU's hex method, with a one-line note; the picture is neither black nor
    grey.
"""
import json, os, re, subprocess, sys, tempfile

import numpy as np

FAILS = []


def check(ok, what):
    print(("ok:   " if ok else "FAIL: ") + what)
    if not ok:
        FAILS.append(what)


def run(*args):
    r = subprocess.run([PHX] + list(args), capture_output=True, text=True)
    return r.returncode, r.stdout, r.stderr


def no_dup_keys(pairs):
    keys = [k for k, _ in pairs]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise ValueError("repeated keys %s" % dup)
    return dict(pairs)


def strict_json(text):
    return json.loads(text, object_pairs_hook=no_dup_keys)


def tables(tools):
    """verb -> (options [(name, takes_value, default or None)], camera) from the sources."""
    src = open(os.path.join(tools, "phx.c")).read() + open(os.path.join(tools, "cli.c")).read()
    opts = {}
    for name, body in re.findall(r"const cli_opt (\w+)\[\] = \{(.*?)\{NULL, 0, NULL, NULL, NULL\}",
                                 src, re.S):
        entries = re.findall(r'\{"([\w-]+)",\s*[^,]+,\s*(NULL|"[^"]*"),\s*(NULL|"[^"]*")', body)
        opts[name] = [(n, a != "NULL", None if d == "NULL" else d.strip('"')) for n, a, d in entries]
    verbs = {}
    for verb, table, camera in re.findall(
            r'static const cli_verb \w+ = \{\s*"(\w+)",.*?(\w+_opts_table), (\d)', src, re.S):
        verbs[verb] = (opts[table] + (opts["cli_camera_opts"] if camera == "1" else []), camera == "1")
    return verbs


def option_block(help_text, name):
    """The lines of one option's entry in a help text, joined."""
    lines = help_text.splitlines()
    for i, line in enumerate(lines):
        if re.match(r"(  -\w, |      )--%s( |$)" % re.escape(name), line):
            block = [line]
            for nxt in lines[i + 1:]:
                if re.match(r"(  -\w, |      )--[\w-]+", nxt) or not nxt.startswith(" " * 10):
                    break
                block.append(nxt)
            return " ".join(" ".join(block).split())
    return None


def test_help(verbs):
    rc, out, err = run("--help")
    check(rc == 0 and all(re.search(r"^\s+%s\s" % v, out, re.M) for v in verbs),
          "phx --help exits 0 and lists the verbs %s" % sorted(verbs))
    check(len(verbs) >= 5, "the sources define the verbs (found %s)" % sorted(verbs))
    for verb, (opts, camera) in verbs.items():
        for form in (["--help"], ["-h"], ["help"]):
            args = ["help", verb] if form == ["help"] else [verb] + form
            rc, out, err = run(*args)
            check(rc == 0 and out.startswith("usage: phx %s" % verb) and not err,
                  "phx %s exits 0 with the usage" % " ".join(args))
        _, text, _ = run(verb, "--help")
        for name, takes_value, default in opts:
            block = option_block(text, name)
            check(block is not None, "%s --help shows --%s" % (verb, name))
            if block and default:
                check("(default: %s)" % " ".join(default.split()) in block,
                      "%s --help gives --%s's default (%s)" % (verb, name, default))
        # The other way: every option the help shows is one the parser knows.
        # Option entries start at column 2 ("  -o, --output") or 6; wrapped text at 30.
        shown = re.findall(r"^(?:  -\w, |      )--([\w-]+)( \S+)?", text, re.M)
        check(len(shown) == len(opts) + 1, "%s --help shows %d options, the tables hold %d (+ help)" % (
            verb, len(shown), len(opts)))
        for name, arg in shown:
            if name == "help":
                continue
            rc, out, err = run(verb, "--" + name, *(["x"] if arg else []))
            check("unknown option" not in err, "%s accepts --%s (%s)" % (verb, name, err.strip()[:80]))
        rc, out, err = run(verb, "--bogus-option=1")
        check(rc == 2 and err.count("\n") == 1 and "--bogus-option" in err and
              "phx %s --help" % verb in err and "=1" not in err and not out,
              "%s: an unknown option is one line naming it and phx %s --help (%s)" % (
                  verb, verb, err.strip()))


def test_parsing(tmp):
    box = "gen:warpedbox?n=4"
    a, b = os.path.join(tmp, "a.npy"), os.path.join(tmp, "b.npy")
    r1 = run("render", box, "--model", "xray", "--method", "reference", "--size", "16x12",
             "--position", "0.6,0.4,4", "-o", a)
    r2 = run("render", "--model=xray", "--method=reference", "--size=16x12",
             "--position=0.6,0.4,4", "--output=" + b, box)
    check(r1[0] == 0 and r2[0] == 0, "render takes --opt value and --opt=value (%s %s)" % (
        r1[2].strip(), r2[2].strip()))
    if r1[0] == 0 and r2[0] == 0:
        check(np.array_equal(np.load(a), np.load(b)) and np.load(a).shape == (12, 16, 1),
              "--opt=value and --opt value give the same image")
    rc, _, err = run("render", box, "--quiet=1", "-o", a)
    check(rc == 2 and "--quiet takes no value" in err, "a flag given a value is an error (%s)" % err.strip())
    rc, _, err = run("render", box, "-o")
    check(rc == 2 and "needs a value" in err and err.count("\n") == 1, "a missing value: one line (%s)" % err.strip())
    rc, _, err = run("stats", "--rand", "10", "--thr", "1")
    check(rc == 0, "unambiguous prefixes of long options work (%s)" % err.strip())
    for verb, extra in (("stats", ["--random", "10"]), ("render", [box, "-o", a]), ("sort", [box])):
        for bad in ("0", "1025", "2147483648", "4x"):
            rc, _, err = run(verb, *extra, "--threads", bad)
            check(rc == 2 and "1..1024" in err, "%s --threads %s: the one range 1..1024 (%s)" % (
                verb, bad, err.strip()))
        rc, _, err = run(verb, *extra, "--threads", "1024")
        check(rc == 0, "%s --threads 1024 is accepted (%s)" % (verb, err.strip()))


def test_json(tmp):
    box = "gen:warpedbox?n=4"
    img = os.path.join(tmp, "j.npy")
    runs = [["stats", "--random", "1000"], ["stats", "gen:shell"], ["sort", "gen:shell"],
            ["sort", box, "--mode", "centroid"]]
    for method in ("reference", "hex", "exact", "tets"):
        for model in (["--model", "xray"], ["--model", "emission"], ["--model", "tf"], []):
            runs.append(["render", "gen:shell", "--quiet", "--size", "24x16", "--method", method,
                         "-o", img] + model)
    for args in runs:
        rc, out, err = run(*args)
        try:
            d = strict_json(out)
            ok = rc == 0 and isinstance(d, dict)
        except ValueError as e:
            ok, err = False, str(e)
        check(ok, "JSON of phx %s parses with no key twice (%s)" % (" ".join(args), err.strip()[:120]))
    rc, out, err = run("compare", img, img)
    check(rc == 0 and strict_json(out)["rmse"] == 0, "compare's JSON (%s)" % err.strip())


def test_unwritable(tmp):
    afile = os.path.join(tmp, "plain-file")
    open(afile, "w").close()
    # (A read-only directory is no test under root, which writes anywhere.)
    for path in ("/nonexistent/dir/x", afile + "/x"):
        rc, out, err = run("export", "gen:shell", "-o", path + ".vts")
        check(rc != 0 and err.count("\n") == 1 and path in err and not os.path.exists(path + ".vts"),
              "export to %s.vts fails with one line (%s)" % (path, err.strip()))
        for ext in ("exr", "pfm", "npy", "png"):
            rc, out, err = run("render", "gen:shell", "--quiet", "--size", "8x8", "--model", "xray",
                               "-o", path + "." + ext)
            check(rc != 0 and path in err and "cannot" in err and not out,
                  "render -o %s.%s fails naming the path (%s)" % (path, ext, err.strip()))


def test_arrays(tmp, data):
    comb = os.path.join(data, "combustor", "combxyz.bin")
    q = os.path.join(data, "combustor", "combq.bin")
    if not os.path.exists(q):
        print("skip: array checks need", q)
        return
    out = os.path.join(tmp, "e.npy")
    rc, so, err = run("render", comb, "--q", q, "--model", "emission", "--size", "8x8", "-o", out)
    check(rc == 2 and err.count("\n") == 1 and "Density, Momentum" in err and "--emission-array" in err
          and not os.path.exists(out),
          "--model emission without an emission array: error naming the arrays and the option (%s)" % err.strip())
    vts = os.path.join(tmp, "shell.vts")
    run("export", "gen:shell", "-o", vts)
    for opt, model in (("--emission-array", "emission"), ("--extinction-array", "xray"),
                       ("--scalars", "tf")):
        rc, so, err = run("render", vts, "--model", model, opt, "nope", "--size", "8x8", "-o", out)
        check(rc == 2 and err.count("\n") == 1 and "'nope'" in err and "kappa" in err,
              "%s nope: error naming the grid's arrays (%s)" % (opt, err.strip()))
    rc, so, err = run("render", vts, "--model", "emission", "--quiet", "--size", "8x8", "-o", out)
    check(rc == 0 and strict_json(so)["emission_array"] == "emission",
          "an exported grid's emission array is found by its name")


def test_defaults(tmp, data):
    png, npy = os.path.join(tmp, "d.png"), os.path.join(tmp, "d.npy")
    rc, out, err = run("render", "gen:shell", "--size", "96x96", "-o", npy)
    d = strict_json(out) if rc == 0 else {}
    check(d.get("model") == "tf" and d.get("method") == "hex" and d.get("scalars") == "density",
          "phx render INPUT -o OUT: tf of the first point array on hex (%s)" % {
              k: d.get(k) for k in ("model", "method", "scalars")})
    check(err.count("\n") == 1 and "note" in err and "density" in err and "tf" in err,
          "one note on stderr says what the defaults chose (%s)" % err.strip())
    if rc == 0:
        a = np.load(npy)
        lit = (a.max(axis=2) > 0.05).mean()
        colour = np.abs(a[..., 0] - a[..., 2]).max()
        check(lit > 0.1 and colour > 0.1 and a.max() <= 1.0,
              "the default picture is lit (%.0f%%), coloured (|R-B| up to %.2f), not saturated" % (
                  100 * lit, colour))
    rc, out, err = run("render", "gen:shell", "--size", "96x96", "--quiet", "-o", png)
    check(rc == 0 and not err, "--quiet silences the note")
    rc, out, err = run("render", "gen:shell", "--size", "8x8", "--method", "reference", "-o", npy)
    check(rc == 0 and strict_json(out)["method"] == "reference", "the reference stays reachable")
    cases = [(os.path.join(data, "cgns-multi-airfoil", "multi.cgns"), "tf", "cell array 'Density'"),
             (os.path.join(data, "combustor", "combxyz.bin"), "xray", "no point or cell arrays")]
    for path, model, note in cases:
        if not os.path.exists(path):
            print("skip: no", path)
            continue
        rc, out, err = run("render", path, "--size", "16x16", "-o", npy)
        check(rc == 0 and strict_json(out)["model"] == model and note in err and err.count("\n") == 1,
              "%s: the default falls back to %s and says so (%s)" % (os.path.basename(path), model, err.strip()))


def main():
    global PHX
    PHX, tools, data = sys.argv[1], sys.argv[2], sys.argv[3]
    verbs = tables(tools)
    with tempfile.TemporaryDirectory() as tmp:
        test_help(verbs)
        test_parsing(tmp)
        test_json(tmp)
        test_unwritable(tmp)
        test_arrays(tmp, data)
        test_defaults(tmp, data)
    print("%d failures" % len(FAILS))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
