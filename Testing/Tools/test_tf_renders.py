#!/usr/bin/python3
"""test_tf_renders.py PHX DATA_DIR [--update] - transfer-function renders of real grids.

Renders the combustor (Density) and the LOX post (StagnationEnergy) with `phx render
--model tf` and the presets of Testing/Data, with the cameras and sizes of
Testing/Data/tf_renders.json, and checks:
  - determinism: each image's float statistics (per band mean, rms, min, max, and the
    means of an 8x8 grid of tiles) match the ones stored in tf_renders.json to 1e-6
    relative (stored by --update from this program; a regression check, not accuracy:
    accuracy is tested against analytic answers in test_ref's tf section);
  - 1 and 2 threads give bitwise the same image;
  - the image is not blank: more than 20% of its pixels are lit, and it is not saturated;
  - bilinear and triangle faces differ by little (face-model error, printed).
"""
import json, os, subprocess, sys, tempfile
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = os.path.join(HERE, "..", "Data", "tf_renders.json")


def render(phx, data, case, out, *extra):
    args = [phx, "render", os.path.join(data, case["input"]), "--quiet", "--model", "tf", "--method", "reference",
            "-o", out] + case["args"] + list(extra)
    if "q" in case:
        args[3:3] = ["--q", os.path.join(data, case["q"])]
    args = [a.replace("@DATA@", os.path.join(HERE, "..", "Data")) for a in args]
    r = subprocess.run(args, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit("FAIL: %s: %s" % (" ".join(args), r.stderr.strip()))
    return json.loads(r.stdout)


def stats(img):
    h, w, b = img.shape
    tiles = img[: h - h % 8, : w - w % 8].reshape(8, h // 8, 8, w // 8, b).mean(axis=(1, 3))
    return {"mean": img.mean(axis=(0, 1)).tolist(), "rms": np.sqrt((img.astype(np.float64) ** 2).mean(axis=(0, 1))).tolist(),
            "min": img.min(axis=(0, 1)).tolist(), "max": img.max(axis=(0, 1)).tolist(),
            "tiles": tiles.reshape(-1).tolist()}


def main():
    phx, data = sys.argv[1], sys.argv[2]
    update = "--update" in sys.argv
    if not os.path.isdir(data):
        print("skip: no data directory", data)
        return 77
    spec = json.load(open(CASES))
    fails = 0
    with tempfile.TemporaryDirectory() as tmp:
        for case in spec["cases"]:
            name = case["name"]
            a = os.path.join(tmp, name + ".npy")
            info = render(phx, data, case, a)
            img = np.load(a)
            st = stats(img)
            lit = float((img.max(axis=2) > 0.02).mean())
            print("%s: %dx%d, %.3f s, %d samples, lit %.2f, mean %s" % (
                name, img.shape[1], img.shape[0], info["seconds"], info["tf_samples"], lit,
                np.round(st["mean"], 5).tolist()))
            if update:
                case["stats"] = st
            else:
                for key in ("mean", "rms", "min", "max", "tiles"):
                    want, got = np.array(case["stats"][key]), np.array(st[key])
                    err = np.abs(got - want) / np.maximum(np.abs(want), 1e-3)
                    if err.max() > 1e-6:
                        print("FAIL: %s %s differs from the stored statistics by %.3g (rel)" % (
                            name, key, err.max()))
                        fails += 1
            b = os.path.join(tmp, name + "-1.npy")
            render(phx, data, case, b, "--threads", "1")
            if not np.array_equal(np.load(b), img):
                print("FAIL: %s: 1 and 2 threads differ" % name)
                fails += 1
            if not (lit > 0.2 and img.max() < 1.0):
                print("FAIL: %s: %.0f%% of pixels lit, max %.3f: blank or saturated" % (
                    name, 100 * lit, img.max()))
                fails += 1
            t = os.path.join(tmp, name + "-t.npy")
            render(phx, data, case, t, "--face-model", "triangles")
            d = np.abs(np.load(t) - img)
            print("  %s: triangles vs bilinear faces: max %.3g, mean %.3g" % (name, d.max(), d.mean()))
            if not d.max() < 0.1:
                print("FAIL: %s: face models differ by %.3g" % (name, d.max()))
                fails += 1
            png = os.path.join(tmp, name + ".png")
            render(phx, data, case, png)
            if os.path.getsize(png) < 1000:
                print("FAIL: %s: PNG is %d bytes" % (name, os.path.getsize(png)))
                fails += 1
    if update:
        with open(CASES, "w") as f:  # one line per case: short diffs on --update
            f.write('{"cases": [\n' + ",\n".join(json.dumps(c) for c in spec["cases"]) + "\n]}\n")
        print("updated", CASES)
    print("%d failures" % fails)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
