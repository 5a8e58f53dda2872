#!/usr/bin/env python3
"""voltex against its peers, measured side by side (issue 21).

Renders one volume with VTK's FixedPoint CPU ray caster (shaded and unshaded), VTK's GPU ray
caster (composite and iso), pygfx's iso ray caster and voltex's IOS (plain, ERT 0.98,
ERT + TF skipping; lit composite, unlit composite, lit first-hit iso), all at the same TF,
orthographic view, viewport, one-voxel step and Blinn-Phong headlight. Each renderer runs in
its own process after the machine is idle (1-minute load average below --idle-load per
core); each figure is the median wall time of --frames frames after one untimed frame:

  VTK      vtkRenderWindow.Render() + WaitForCompletion() (EGL offscreen, Mesa llvmpipe GL)
  pygfx    RenderCanvas.draw() (offscreen; includes reading the frame back)
  voltex   `voltex render --frames N`: its "frame: submit-to-fence" median

The images are compared (coverage and mean colour, bounds stated in the report) against
voltex plain of the same column, so that the same work is timed. Run through run.sh, which
installs VTK and pygfx into a local venv; `peers.py --help` lists the options.
"""

import argparse
import datetime
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", ".."))

# The TF (scalar r g b a, non-associated, linear between points; opacity per voxel of the
# finest axis): transparent below 0.15, as the issue asks.
TF_POINTS = [
    (0.00, (0.0, 0.0, 0.0, 0.0)),
    (0.15, (1.0, 0.55, 0.25, 0.0)),
    (0.35, (1.0, 0.55, 0.25, 0.05)),
    (0.60, (0.95, 0.85, 0.60, 0.30)),
    (1.00, (1.0, 1.0, 1.0, 0.60)),
]
ISO = 0.5
ISO_COLOR = (0.9, 0.85, 0.7)  # voltex's default iso_color
# Blinn-Phong, voltex's defaults (thesis Eq 3.9), the light a headlight.
AMBIENT, DIFFUSE, SPECULAR, SHININESS = 0.25, 0.75, 0.35, 24.0
ORTHO_HALF_HEIGHT = 0.9  # of the largest physical axis (src/scene/camera.rs)
COVER_LEVEL = 4.0 / 255.0  # a pixel is covered where its largest channel exceeds this

# Bounds on the image checks, against voltex plain of the same column. voltex's own
# accelerations must leave the image alone (ERT 0.98 biases it slightly); the peers shade
# differently (VTK's FixedPoint quantises normals into a shading table, pygfx lights in a
# physical colour space with its own specular), so only their footprint is held tightly.
BOUNDS = {
    "voltex": {"coverage": 0.01, "mean": 0.02},
    "peer": {"coverage": 0.03, "mean": 0.05},
}

COLUMNS = [("lit", "lit composite"), ("unlit", "unlit composite"), ("iso", "lit first-hit iso (0.5)")]


class Fail(Exception):
    pass


def die(msg, code=2):
    print(f"peers: error: {msg}", file=sys.stderr)
    sys.exit(code)


# ---------------------------------------------------------------------------------------
# The volume


def make_volume(path, size, seed, noise):
    """The issue's volume: a thin spherical shell, eight Gaussian blobs and 6% white noise
    everywhere, float32 in [0, 1], size^3, little-endian raw (x fastest).

    noise "uniform": uniform in [-0.06, 0.06], so empty space stays below the TF's 0.15 and
    TF skipping has empty blocks to skip (what the issue's figures imply: skipping halves its
    lit composite time). "gaussian": sigma 0.06, which crosses 0.15 in 0.6% of the voxels,
    i.e. in every 8^3 block and 84% of the 4^3 blocks (the default), so TF skipping finds
    little to skip."""
    import numpy as np

    rng = np.random.default_rng(seed)
    c = (np.arange(size, dtype=np.float32) + 0.5) / size - 0.5  # voxel centres, box [-0.5, 0.5]
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    r = np.sqrt(x * x + y * y + z * z)
    width = max(1.5 / size, 0.006)  # about 1.5 voxels at 256
    vol = np.exp(-(((r - 0.40) / width) ** 2)).astype(np.float32)
    del r
    for _ in range(8):
        d = rng.normal(size=3)
        centre = d / np.linalg.norm(d) * rng.uniform(0.05, 0.28)
        sigma = rng.uniform(0.03, 0.07)
        amp = rng.uniform(0.6, 1.0)
        q = ((x - centre[0]) ** 2 + (y - centre[1]) ** 2 + (z - centre[2]) ** 2) / (2 * sigma * sigma)
        np.maximum(vol, (amp * np.exp(-q)).astype(np.float32), out=vol)
    del x, y, z
    if noise == "gaussian":
        vol += rng.normal(0.0, 0.06, size=vol.shape).astype(np.float32)
    else:
        vol += rng.uniform(-0.06, 0.06, size=vol.shape).astype(np.float32)
    np.clip(vol, 0.0, 1.0, out=vol)
    vol.astype("<f4").tofile(path)


RAW_TYPES = {"u8": "u1", "u16": "u2", "i16": "i2", "f32": "f4"}
TYPE_RANGE = {"u8": (0.0, 255.0), "u16": (0.0, 65535.0)}


def load_volume(spec):
    """(array (z, y, x) float32 in [0, 1] after the window, spacing (x, y, z))."""
    import numpy as np

    if spec["kind"] == "raw":
        dt = np.dtype(RAW_TYPES[spec["type"]]).newbyteorder("<" if spec["endian"] == "little" else ">")
        nx, ny, nz = spec["dims"]
        a = np.fromfile(spec["path"], dtype=dt)
        if a.size != nx * ny * nz:
            raise Fail(f"{spec['path']}: {a.size * dt.itemsize} bytes, but dims {nx}x{ny}x{nz} of {spec['type']} need {nx * ny * nz * dt.itemsize}")
        a = a.reshape(nz, ny, nx).astype(np.float32)
        spacing = spec["spacing"]
    else:
        import vtk
        from vtk.util import numpy_support as ns

        p = spec["path"]
        low = p.lower()
        reader = vtk.vtkNrrdReader() if low.endswith((".nrrd", ".nhdr")) else vtk.vtkNIFTIImageReader()
        reader.SetFileName(p)
        reader.Update()
        img = reader.GetOutput()
        nx, ny, nz = img.GetDimensions()
        if nx * ny * nz <= 1 or img.GetPointData().GetScalars() is None:
            raise Fail(f"{p}: VTK could not read a volume from it")
        a = ns.vtk_to_numpy(img.GetPointData().GetScalars()).astype(np.float32).reshape(nz, ny, nx)
        spacing = spec["spacing"] or list(img.GetSpacing())
    lo, hi = spec["window"]
    a = np.clip((a - lo) / (hi - lo), 0.0, 1.0).astype(np.float32)
    return np.ascontiguousarray(a), [float(s) for s in spacing]


def volume_window(spec):
    """voltex's default window (type range for u8/u16, data range for i16/f32), unless given."""
    if spec.get("window"):
        return spec["window"]
    if spec["kind"] == "raw" and spec["type"] in TYPE_RANGE:
        return list(TYPE_RANGE[spec["type"]])
    import numpy as np

    if spec["kind"] == "raw":
        dt = np.dtype(RAW_TYPES[spec["type"]]).newbyteorder("<" if spec["endian"] == "little" else ">")
        a = np.fromfile(spec["path"], dtype=dt)
        nx, ny, nz = spec["dims"]
        if a.size != nx * ny * nz:
            raise Fail(f"{spec['path']}: {a.size * dt.itemsize} bytes, but dims {nx}x{ny}x{nz} of {spec['type']} need {nx * ny * nz * dt.itemsize}")
    else:
        import vtk
        from vtk.util import numpy_support as ns

        low = spec["path"].lower()
        r = vtk.vtkNrrdReader() if low.endswith((".nrrd", ".nhdr")) else vtk.vtkNIFTIImageReader()
        r.SetFileName(spec["path"])
        r.Update()
        s = r.GetOutput().GetPointData().GetScalars()
        if s is None:
            raise Fail(f"{spec['path']}: VTK could not read a volume from it")
        a = ns.vtk_to_numpy(s)
    lo, hi = float(a.min()), float(a.max())
    if hi <= lo:
        raise Fail(f"{spec['path']}: the volume is constant ({lo}); give --window")
    return [lo, hi]


def geometry(dims, spacing):
    """Physical extent per axis (dims x spacing, as voltex), the largest, the finest voxel."""
    ext = [dims[i] * spacing[i] for i in range(3)]
    return ext, max(ext), min(spacing)


# ---------------------------------------------------------------------------------------
# Workers: each renderer in its own process; they print one JSON line.


def image_stats(rgb):
    """Coverage (share of pixels whose largest channel exceeds COVER_LEVEL) and the mean
    colour over all pixels, composited over black, in [0, 1]."""
    import numpy as np

    f = rgb[..., :3].astype(np.float64) / 255.0
    return {"coverage": float((f.max(axis=2) > COVER_LEVEL).mean()), "mean": [float(v) for v in f.reshape(-1, 3).mean(axis=0)]}


def save_png(rgb, path):
    from PIL import Image

    Image.fromarray(rgb[..., :3].copy()).save(path)


def worker_vtk(a):
    import numpy as np
    import vtk
    from vtk.util import numpy_support as ns

    spec = json.loads(a.spec)
    vol, spacing = load_volume(spec)
    nz, ny, nx = vol.shape
    ext, lmax, unit = geometry([nx, ny, nz], spacing)
    step = lmax / a.samples

    img = vtk.vtkImageData()
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(*spacing)
    img.GetPointData().SetScalars(ns.numpy_to_vtk(vol.ravel(), deep=True))

    rw = vtk.vtkRenderWindow()
    rw.SetOffScreenRendering(1)
    rw.SetMultiSamples(0)
    rw.SetSize(a.width, a.height)
    ren = vtk.vtkRenderer()
    ren.SetBackground(0, 0, 0)
    rw.AddRenderer(ren)

    if a.mapper == "fixed":
        m = vtk.vtkFixedPointVolumeRayCastMapper()
        m.SetInteractiveSampleDistance(step)
    else:
        m = vtk.vtkGPUVolumeRayCastMapper()
        m.SetUseJittering(0)
        m.LockSampleDistanceToInputSpacingOff()
    m.SetInputData(img)
    m.AutoAdjustSampleDistancesOff()
    m.SetSampleDistance(step)
    m.SetImageSampleDistance(1.0)

    p = vtk.vtkVolumeProperty()
    ctf = vtk.vtkColorTransferFunction()
    otf = vtk.vtkPiecewiseFunction()
    if a.mode == "iso":
        m.SetBlendModeToIsoSurface()
        p.GetIsoSurfaceValues().SetValue(0, ISO)
        ctf.AddRGBPoint(0.0, *ISO_COLOR)
        ctf.AddRGBPoint(1.0, *ISO_COLOR)
        otf.AddPoint(0.0, 1.0)
        otf.AddPoint(1.0, 1.0)
    else:
        m.SetBlendModeToComposite()
        for s, (r, g, b, al) in TF_POINTS:
            ctf.AddRGBPoint(s, r, g, b)
            otf.AddPoint(s, al)
    p.SetColor(ctf)
    p.SetScalarOpacity(otf)
    p.SetScalarOpacityUnitDistance(unit)
    p.SetInterpolationTypeToLinear()
    p.SetShade(1 if a.mode in ("lit", "iso") else 0)
    p.SetAmbient(AMBIENT)
    p.SetDiffuse(DIFFUSE)
    p.SetSpecular(SPECULAR)
    p.SetSpecularPower(SHININESS)
    v = vtk.vtkVolume()
    v.SetMapper(m)
    v.SetProperty(p)
    ren.AddVolume(v)

    centre = [(d - 1) * s / 2 for d, s in zip([nx, ny, nz], spacing)]
    cam = ren.GetActiveCamera()
    cam.ParallelProjectionOn()
    cam.SetFocalPoint(*centre)
    cam.SetPosition(centre[0], centre[1], centre[2] + 4 * lmax)
    cam.SetViewUp(0, 1, 0)
    cam.SetParallelScale(ORTHO_HALF_HEIGHT * lmax)
    ren.ResetCameraClippingRange()
    # The renderer's automatic light is a headlight (follows the camera).

    rw.Render()
    rw.WaitForCompletion()
    times = []
    for _ in range(a.frames):
        cam.Modified()
        t0 = time.perf_counter()
        rw.Render()
        rw.WaitForCompletion()
        times.append((time.perf_counter() - t0) * 1e3)

    w2i = vtk.vtkWindowToImageFilter()
    w2i.SetInput(rw)
    w2i.SetInputBufferTypeToRGB()
    w2i.ReadFrontBufferOff()
    w2i.Update()
    out = w2i.GetOutput()
    wx, wy, _ = out.GetDimensions()
    rgb = ns.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(wy, wx, -1)[::-1].astype(np.uint8)
    save_png(rgb, a.png)
    caps = rw.ReportCapabilities() or ""
    gl = re.search(r"OpenGL renderer string:\s*(.*)", caps)
    glv = re.search(r"OpenGL version string:\s*(.*)", caps)
    print(json.dumps({
        "times": times, "stats": image_stats(rgb),
        "driver": f"{type(rw).__name__}, GL {glv.group(1).strip() if glv else '?'}, {gl.group(1).strip() if gl else '?'}",
        "version": f"VTK {vtk.vtkVersion.GetVTKVersion()}",
    }))


def worker_pygfx(a):
    import numpy as np
    import pygfx as gfx
    import wgpu
    from rendercanvas.offscreen import RenderCanvas

    spec = json.loads(a.spec)
    vol, spacing = load_volume(spec)
    nz, ny, nx = vol.shape
    ext, lmax, unit = geometry([nx, ny, nz], spacing)

    canvas = RenderCanvas(size=(a.width, a.height), pixel_ratio=1)
    renderer = gfx.renderers.WgpuRenderer(canvas, pixel_scale=1, ppaa="none")
    scene = gfx.Scene()
    scene.add(gfx.Background.from_color("#000"))
    cmap = gfx.Texture(np.tile(np.array([*ISO_COLOR, 1.0], np.float32), (256, 1)), dim=1)
    # pygfx marches sqrt(n)/20 voxels (clamped to [0.1, 0.8]) times step_size: one voxel here.
    rel = min(max(max(nx, ny, nz) ** 0.5 / 20.0, 0.1), 0.8)
    voxel_step = lmax / a.samples / min(spacing)  # the step in voxels of the finest axis
    mat = gfx.VolumeIsoMaterial(clim=(0, 1), map=cmap, threshold=ISO, step_size=voxel_step / rel,
                                shininess=SHININESS, interpolation="linear")
    v = gfx.Volume(gfx.Geometry(grid=gfx.Texture(vol, dim=3)), mat)
    v.local.scale = tuple(spacing)
    scene.add(v)
    centre = [(d - 1) * s / 2 for d, s in zip([nx, ny, nz], spacing)]
    h = 2 * ORTHO_HALF_HEIGHT * lmax
    cam = gfx.OrthographicCamera(h * a.width / a.height, h, maintain_aspect=True)
    cam.local.position = (centre[0], centre[1], centre[2] + 4 * lmax)
    cam.look_at(centre)
    scene.add(gfx.AmbientLight(intensity=AMBIENT * 4))
    light = gfx.DirectionalLight(intensity=DIFFUSE * 4)
    light.local.position = cam.local.position
    light.target.local.position = centre
    scene.add(light)
    scene.add(light.target)
    canvas.request_draw(lambda: renderer.render(scene, cam))
    np.asarray(canvas.draw())
    times = []
    for _ in range(a.frames):
        t0 = time.perf_counter()
        im = canvas.draw()
        times.append((time.perf_counter() - t0) * 1e3)
    rgba = np.asarray(im)
    save_png(rgba, a.png)
    info = renderer.device.adapter.info
    print(json.dumps({
        "times": times, "stats": image_stats(rgba),
        "driver": f"wgpu {info.get('backend_type', '?')}, {info.get('device', '?')}, {info.get('description', '?')}",
        "version": f"pygfx {gfx.__version__}, wgpu-py {wgpu.__version__}",
    }))


# ---------------------------------------------------------------------------------------
# voltex


def voltex_scene(spec, mode, accel, a):
    """A scene file holding only keys that take effect (voltex runs with --strict)."""
    q = json.dumps
    lines = ['technique = "ios"']
    if mode == "iso":
        lines += ['classification = "iso"', f"iso = {ISO}", f"iso_color = {list(ISO_COLOR)}"]
    else:
        lines += ['classification = "post"', f"tf = {q(a.tf_path)}", f"lighting = {'true' if mode == 'lit' else 'false'}"]
    lines += [f"samples = {a.samples}", "background = [0.0, 0.0, 0.0]", "", "[dataset]"]
    if spec["kind"] == "raw":
        lines += ['kind = "raw"', f"path = {q(spec['path'])}", f"dims = {list(spec['dims'])}",
                  f"type = {q(spec['type'])}", f"endian = {q(spec['endian'])}"]
    else:
        lines += ['kind = "file"', f"path = {q(spec['path'])}"]
    if spec["spacing"]:
        lines += [f"spacing = {[float(s) for s in spec['spacing']]}"]
    lines += [f"window = {[float(w) for w in spec['window']]}", "",
              "[viewport]", f"width = {a.width}", f"height = {a.height}", "",
              "[camera]", 'projection = "orthographic"', "yaw = 0.0", "pitch = 0.0", ""]
    if mode != "unlit":
        lines += ["[light]", "direction = [0.0, 0.0, 1.0]", f"ambient = {AMBIENT}", f"diffuse = {DIFFUSE}",
                  f"specular = {SPECULAR}", f"shininess = {SHININESS}", ""]
    lines += ["[accel]"]
    if mode != "iso":
        lines += [f"ert = {accel.get('ert', 1.0)}"]
    lines += [f"skipping = {q(accel.get('skipping', 'off'))}"]
    for k, val in accel.get("extra", {}).items():
        lines += [f"{k} = {val}"]
    return "\n".join(lines) + "\n"


def run_voltex(spec, mode, accel, a, name, sets=()):
    import numpy as np
    from PIL import Image

    scene = os.path.join(a.out, f"{name}.toml")
    with open(scene, "w") as f:
        f.write(voltex_scene(spec, mode, accel, a))
    png = os.path.join(a.out, f"{name}.png")
    cmd = [a.voltex, "render", scene, "--strict", "--validation", "off", "--frames", str(a.frames + 1), "-o", png]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp")))
    text = r.stdout + r.stderr
    with open(os.path.join(a.out, f"{name}.log"), "w") as f:
        f.write(" ".join(cmd) + "\n" + text)
    if r.returncode != 0:
        raise Fail(f"voltex failed on {scene} (exit {r.returncode}):\n{text.strip()}")
    fm = re.search(r"frame: submit-to-fence ([\d.]+) ms \(min ([\d.]+), max ([\d.]+)\)", text)
    dev = re.search(r"(?i)device: \[\d+\] (.*)", text)
    if not fm:
        raise Fail(f"voltex printed no 'frame: submit-to-fence' line for {scene}:\n{text.strip()}")
    passes = re.findall(r"pass (\S+): GPU ([\d.]+) ms", text)
    frags = sum(int(n) for n in re.findall(r"(\d+) fragment invocations", text))
    rgb = np.asarray(Image.open(png).convert("RGB"))
    return {
        "median": float(fm.group(1)), "min": float(fm.group(2)), "max": float(fm.group(3)),
        "stats": image_stats(rgb), "driver": dev.group(1).strip() if dev else "?",
        "passes": passes, "fragments": frags, "log": text,
    }


def voltex_samples(a, name, sets=()):
    """Samples per ray from the ray caster's own counter (`--samples-out`), in one untimed
    frame of the scene run_voltex wrote: a count, independent of the clock and the load."""
    scene = os.path.join(a.out, f"{name}.toml")
    heat = os.path.join(a.out, f"{name}-samples.png")
    cmd = [a.voltex, "render", scene, "--strict", "--validation", "off", "--frames", "1",
           "-o", os.path.join(a.out, f"{name}-counted.png"), "--samples-out", heat]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    m = re.search(r"samples per ray: mean ([\d.]+) over the (\d+) rays that entered the volume, max (\d+)", r.stdout + r.stderr)
    g = re.search(r"samples per ray its SIMD group ran \(subgroupMax, subgroupSize (\d+)\): mean ([\d.]+)", r.stdout + r.stderr)
    # Where the scene skips or leaps: the look-ups of the skip map and the leap distance.
    k = re.search(r"look-ups per ray of the skip map and the leap distance: mean ([\d.]+), max (\d+)"
                  r"(?:; its SIMD group made ([\d.]+))?", r.stdout + r.stderr)
    if r.returncode != 0 or not m or not g:
        raise Fail(f"voltex --samples-out failed on {scene} (exit {r.returncode}):\n{(r.stdout + r.stderr).strip()}")
    return {"mean": float(m.group(1)), "rays": int(m.group(2)), "max": int(m.group(3)),
            "group": float(g.group(2)), "lanes": int(g.group(1)),
            "lookups": (float(k.group(1)), float(k.group(3)) if k.group(3) else None) if k else None}


# ---------------------------------------------------------------------------------------
# The idle machine


def cpu_busy(seconds=2.0):
    def snap():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return sum(v), v[3] + v[4]

    t0, i0 = snap()
    time.sleep(seconds)
    t1, i1 = snap()
    return 1.0 - (i1 - i0) / max(t1 - t0, 1)


def wait_idle(a, what):
    """Block until the 1-minute load average is below a.idle_load per core and the CPUs
    were busy less than that share of 2 s (bounded by a.idle_wait seconds). Returns the load
    it started at, or raises Fail."""
    ncpu = os.cpu_count() or 1
    limit = a.idle_load * ncpu
    t0 = time.time()
    said = -1e9
    while True:
        load = os.getloadavg()[0]
        if load < limit:
            busy = cpu_busy()  # the load average lags by a minute: the CPUs must be idle now too
            if busy < a.idle_load:
                return {"load1": load, "busy": busy, "idle": True}
        waited = time.time() - t0
        if waited >= a.idle_wait:
            if a.allow_load:
                print(f"peers: {what}: not idle after {waited:.0f} s (load {load:.2f} >= {limit:.2f}); "
                      "measuring anyway (--allow-load): this figure is NOT a performance result", file=sys.stderr)
                return {"load1": load, "busy": cpu_busy(), "idle": False}
            raise Fail(f"the machine did not become idle for {what}: 1-minute load average {load:.2f} after "
                       f"{waited:.0f} s, limit {limit:.2f} ({a.idle_load} per core x {ncpu}); rerun when it is "
                       "idle, or pass --allow-load to measure anyway (figures labelled as taken under load)")
        if time.time() - said > 30:
            print(f"peers: waiting for an idle machine before {what}: load {load:.2f}, limit {limit:.2f} "
                  f"({waited:.0f} of {a.idle_wait:.0f} s)", file=sys.stderr)
            said = time.time()
        time.sleep(5)


# ---------------------------------------------------------------------------------------
# The run


def run_worker(a, kind, mapper, mode, spec, name):
    png = os.path.join(a.out, f"{name}.png")
    cmd = [sys.executable, os.path.abspath(__file__), f"--worker={kind}", "--mapper", mapper, "--mode", mode,
           "--spec", json.dumps(spec), "--png", png, "--frames", str(a.frames), "--samples", str(a.samples),
           "--viewport", str(a.width), str(a.height), "--out", a.out]
    env = dict(os.environ)
    env.setdefault("XDG_RUNTIME_DIR", "/tmp")
    if not env.get("DISPLAY"):
        env.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    with open(os.path.join(a.out, f"{name}.log"), "w") as f:
        f.write(r.stdout + r.stderr)
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("{")]
    if r.returncode != 0 or not line:
        raise Fail(f"{name} failed (exit {r.returncode}):\n{(r.stdout + r.stderr).strip()[-3000:]}")
    d = json.loads(line[-1])
    t = sorted(d["times"])
    d.update(median=statistics.median(t), min=t[0], max=t[-1])
    return d


# voltex's scalar-only texture with gradients computed where a sample is lit.
OTF = 'gradient="on-the-fly"'
# voltex's scalar texture with the stored gradient in a texture of its own, read where lit.
SEP = 'gradient_storage="separate"'

# Rows of the table: (key, label, kind, how, columns)
ROWS = [
    ("vtk-fixed", "VTK FixedPoint CPU ray caster (ERT and space leaping built in)", "vtk", "fixed", ["lit", "unlit"]),
    ("vtk-gpu", "VTK GPU ray caster on llvmpipe (OpenGL)", "vtk", "gpu", ["lit", "iso"]),
    ("pygfx", "pygfx iso (wgpu on lavapipe)", "pygfx", "iso", ["iso"]),
    # Scene defaults: gradient_storage = "auto" is separate for the iso column, interleaved for the composites.
    ("voltex-plain", "voltex IOS plain (no ERT)", "voltex", {}, ["lit", "unlit", "iso"]),
    ("voltex-ert", "voltex IOS, ERT 0.98", "voltex", {"ert": 0.98}, ["lit", "unlit"]),
    ("voltex-skip", "voltex IOS, ERT 0.98 + TF skipping", "voltex", {"ert": 0.98, "skipping": "tf"}, ["lit", "unlit", "iso"]),
    # The issue's first step: a scalar-only texture (R16, a quarter of RGBA16's bytes) with the
    # gradient computed where a sample is lit (the hit, for iso), as pygfx does.
    ("voltex-otf", "voltex IOS, scalar-only texture, gradient where lit (`gradient = \"on-the-fly\"`)", "voltex",
     {"sets": [OTF]}, ["lit", "iso"]),
    ("voltex-otf-skip", "voltex IOS, scalar-only + gradient where lit, ERT 0.98 + TF skipping", "voltex",
     {"ert": 0.98, "skipping": "tf", "sets": [OTF]}, ["lit", "iso"]),
    # A stored gradient in its own texture, read only where a sample is lit.
    ("voltex-sep", "voltex IOS, scalar texture + stored gradient read where lit (`gradient_storage = \"separate\"`)",
     "voltex", {"sets": [SEP]}, ["lit", "iso"]),
    ("voltex-sep-skip", "voltex IOS, scalar texture + stored gradient where lit, ERT 0.98 + TF skipping", "voltex",
     {"ert": 0.98, "skipping": "tf", "sets": [SEP]}, ["lit", "iso"]),
]

# The profile (--profile): voltex lit composite, plain, one piece removed or changed at a time.
PROFILE = [
    ("base: lit composite, plain (ERT off, no skipping)", "lit", {}, []),
    ("lighting off (unlit; scalar-only texture)", "unlit", {}, []),
    ("ERT 0.98", "lit", {"ert": 0.98}, []),
    ("ERT 0.98 + TF skipping", "lit", {"ert": 0.98, "skipping": "tf"}, []),
    ("half the samples (step x2)", "lit", {}, ["samples={half}"]),
    ("twice the samples (step / 2)", "lit", {}, ["samples={double}"]),
    ("viewport / 2 per axis", "lit", {}, ["viewport.width={hw}", "viewport.height={hh}"]),
    ("viewport x 2 per axis", "lit", {}, ["viewport.width={dw}", "viewport.height={dh}"]),
    ("volume_precision unorm8 (half the texel bytes)", "lit", {}, ["volume_precision=\"unorm8\""]),
    ("first-hit iso 0.5, plain", "iso", {}, []),
    ("first-hit iso 0.5 + TF skipping", "iso", {"skipping": "tf"}, []),
    ("scalar-only texture, gradient where lit (on the fly)", "lit", {}, [OTF]),
    ("first-hit iso 0.5, scalar-only texture, gradient at the hit", "iso", {}, [OTF]),
    ("stored gradient in its own texture, read where lit", "lit", {}, [SEP]),
    ("first-hit iso 0.5, stored gradient in its own texture, read at the hit", "iso", {}, [SEP]),
]


def machine():
    cpu = "?"
    try:
        with open("/proc/cpuinfo") as f:
            for ln in f:
                if ln.startswith("model name"):
                    cpu = ln.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    os_name = "?"
    try:
        with open("/etc/os-release") as f:
            for ln in f:
                if ln.startswith("PRETTY_NAME="):
                    os_name = ln.split("=", 1)[1].strip().strip('"')
    except OSError:
        pass
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError):
        mem = 0
    return f"{cpu}, {os.cpu_count()} cores, {mem:.0f} GiB, {os_name}, Linux {platform.release()}"


def git_rev():
    try:
        return subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "?"


def shown(path):
    """A path relative to the repository when it lies inside it."""
    rel = os.path.relpath(path, ROOT)
    return path if rel.startswith("..") else rel


def fmt_ms(r):
    s = f"{r['median']:.0f} ms" if r["median"] >= 10 else f"{r['median']:.1f} ms"
    return s + ("" if r["load"]["idle"] else " (under load)")


def compare(ref, r, kind):
    b = BOUNDS["voltex" if kind == "voltex" else "peer"]
    dc = r["stats"]["coverage"] - ref["stats"]["coverage"]
    dm = max(abs(x - y) for x, y in zip(r["stats"]["mean"], ref["stats"]["mean"]))
    ok = abs(dc) <= b["coverage"] and dm <= b["mean"]
    return ok, dc, dm, b


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--volume", help="volume file voltex can read: raw (give --dims, --type) or NIfTI-1 / NRRD (.nii, .nii.gz, .nrrd, .nhdr). Default: generate the issue's volume")
    ap.add_argument("--dims", type=int, nargs=3, metavar=("X", "Y", "Z"), help="raw: dimensions")
    ap.add_argument("--type", choices=sorted(RAW_TYPES), help="raw: voxel type")
    ap.add_argument("--endian", choices=["little", "big"], default="little", help="raw: byte order (default little)")
    ap.add_argument("--spacing", type=float, nargs=3, metavar=("SX", "SY", "SZ"), help="voxel spacing (default 1 1 1; file: the header's)")
    ap.add_argument("--window", type=float, nargs=2, metavar=("LO", "HI"), help="raw values mapped to [0, 1] (default as voltex: type range, or data range for i16/f32)")
    ap.add_argument("--size", type=int, default=256, help="edge of the generated volume (default 256)")
    ap.add_argument("--seed", type=int, default=21, help="seed of the generated volume (default 21)")
    ap.add_argument("--noise", choices=["uniform", "gaussian"], default="uniform", help="the generated volume's 6%% white noise: uniform in [-0.06, 0.06] (default) or Gaussian with sigma 0.06")
    ap.add_argument("--viewport", type=int, nargs="+", default=[512], metavar="N", help="W [H] pixels (default 512)")
    ap.add_argument("--samples", type=int, help="samples across the largest axis (default: its voxel count, one-voxel steps)")
    ap.add_argument("--frames", type=int, default=10, help="timed frames per renderer, after one untimed (default 10)")
    ap.add_argument("--rounds", type=int, default=1, help="run every renderer this many times, each round in the reverse order of the one before; "
                    "figures are the median of the rounds' medians, and a ratio meets its goal only if it does in every round (default 1)")
    ap.add_argument("--idle-load", type=float, default=0.3, help="idle: 1-minute load average below this per core (default 0.3)")
    ap.add_argument("--idle-wait", type=float, default=900, help="seconds to wait for an idle machine before each renderer (default 900)")
    ap.add_argument("--allow-load", action="store_true", help="measure anyway when the machine stays busy; such figures are labelled as taken under load")
    ap.add_argument("--only", help="comma-separated rows to run (vtk-fixed, vtk-gpu, pygfx, voltex-plain, voltex-ert, voltex-skip, voltex-otf, voltex-otf-skip, voltex-sep, voltex-sep-skip)")
    ap.add_argument("--profile", action="store_true", help="instead of the peers: where voltex's time goes, one scene key changed at a time")
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "peers"), help="folder for the volume, scenes, images, logs and report.md (default target/peers)")
    ap.add_argument("--voltex", default=os.path.join(ROOT, "target", "release", "voltex"), help="the voltex binary")
    # worker mode (internal)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--mapper", help=argparse.SUPPRESS)
    ap.add_argument("--mode", help=argparse.SUPPRESS)
    ap.add_argument("--spec", help=argparse.SUPPRESS)
    ap.add_argument("--png", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if len(a.viewport) > 2:
        die("--viewport takes W or W H")
    if a.rounds < 1:
        die(f"--rounds {a.rounds}: give at least 1")
    a.width = a.viewport[0]
    a.height = a.viewport[-1]

    if a.worker:
        try:
            {"vtk": worker_vtk, "pygfx": worker_pygfx}[a.worker](a)
        except Fail as e:
            die(str(e))
        return

    # ---- check the input once, with one clear error
    if a.width < 16 or a.height < 16 or a.width > 4096 or a.height > 4096:
        die(f"--viewport {a.width}x{a.height}: each side must be in [16, 4096]")
    if a.frames < 1 or a.frames > 1000:
        die(f"--frames {a.frames}: must be in [1, 1000]")
    if a.idle_load <= 0 or a.idle_wait < 0:
        die("--idle-load must be positive and --idle-wait not negative")
    if a.only and not set(a.only.split(",")) <= {r[0] for r in ROWS}:
        die(f"--only {a.only}: unknown rows {sorted(set(a.only.split(',')) - {r[0] for r in ROWS})}; "
            f"the rows are {', '.join(r[0] for r in ROWS)}")
    if a.only and a.profile:
        die("--only picks rows of the peers table; --profile runs voltex alone")
    if not os.access(a.voltex, os.X_OK):
        die(f"voltex binary {a.voltex} not found or not executable (cargo build --release)")
    os.makedirs(a.out, exist_ok=True)
    a.out = os.path.abspath(a.out)

    if a.volume:
        path = os.path.abspath(a.volume)
        if not os.path.isfile(path):
            die(f"--volume {a.volume}: no such file")
        low = path.lower()
        if low.endswith((".nii", ".nii.gz", ".nrrd", ".nhdr")):
            if a.dims or a.type:
                die(f"--volume {a.volume}: a NIfTI / NRRD file carries its own dims and type; drop --dims / --type")
            spec = {"kind": "file", "path": path, "spacing": a.spacing}
        else:
            if not a.dims or not a.type:
                die(f"--volume {a.volume}: a raw volume needs --dims X Y Z and --type {{{', '.join(sorted(RAW_TYPES))}}}")
            if min(a.dims) < 2:
                die(f"--dims {a.dims}: every dimension must be at least 2")
            itemsize = int(RAW_TYPES[a.type][1])
            need = a.dims[0] * a.dims[1] * a.dims[2] * itemsize
            have = os.path.getsize(path)
            if have != need:
                die(f"--volume {a.volume}: {have} bytes, but {a.dims[0]}x{a.dims[1]}x{a.dims[2]} {a.type} needs {need}")
            spec = {"kind": "raw", "path": path, "dims": a.dims, "type": a.type, "endian": a.endian, "spacing": a.spacing or [1.0, 1.0, 1.0]}
        label = os.path.basename(path)
    else:
        if a.dims or a.type:
            die("--dims / --type describe a --volume; without one the issue's volume is generated (--size)")
        if a.size < 16 or a.size > 512:
            die(f"--size {a.size}: must be in [16, 512]")
        path = os.path.join(a.out, f"peers-shell-{a.size}-{a.noise}-seed{a.seed}.raw")
        print(f"peers: generating the issue's volume ({a.size}^3 float32, {a.noise} noise, seed {a.seed}) into {path}", file=sys.stderr)
        try:
            make_volume(path, a.size, a.seed, a.noise)
        except OSError as e:
            die(f"could not write the generated volume {path}: {e}")
        spec = {"kind": "raw", "path": path, "dims": [a.size] * 3, "type": "f32", "endian": "little", "spacing": [1.0, 1.0, 1.0]}
        label = f"generated: thin spherical shell (r 0.40, ~1.5 voxels), eight Gaussian blobs, 6% white noise ({'uniform in [-0.06, 0.06]' if a.noise == 'uniform' else 'Gaussian, sigma 0.06'}), clipped to [0, 1], {a.size}^3 float32, seed {a.seed}"
    if a.spacing and min(a.spacing) <= 0:
        die(f"--spacing {a.spacing}: must be positive")
    try:
        spec["window"] = volume_window(dict(spec, window=a.window))
        if spec["window"][1] <= spec["window"][0]:
            die(f"--window {spec['window']}: LO must be below HI")
        if spec["kind"] == "file":
            vol, spacing = load_volume(spec)
            dims = [vol.shape[2], vol.shape[1], vol.shape[0]]
            del vol
        else:
            dims, spacing = spec["dims"], spec["spacing"]
    except Fail as e:
        die(str(e))
    ext, lmax, unit = geometry(dims, spacing)
    if a.samples is None:
        a.samples = int(round(lmax / unit))  # one voxel of the finest axis a step, across the largest
    if a.samples < 2 or a.samples > 8192:
        die(f"--samples {a.samples}: must be in [2, 8192]")

    a.tf_path = os.path.join(a.out, "peers.tf")
    with open(a.tf_path, "w") as f:
        f.write("# tools/bench/peers: transparent below 0.15 (scalar r g b a)\n")
        for s, c in TF_POINTS:
            f.write(f"{s:.2f}  {c[0]} {c[1]} {c[2]}  {c[3]}\n")

    try:
        if a.profile:
            code = profile(a, spec, label, dims, spacing)
        else:
            code = peers(a, spec, label, dims, spacing)
    except Fail as e:
        die(str(e))
    except OSError as e:
        die(f"{e} (writing into {a.out})")
    sys.exit(code)


def header(a, label, dims, spacing, drivers, title):
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    out = [f"# {title}", "",
           f"- date: {now}; voltex {git_rev()}",
           f"- machine: {machine()}",
           ]
    for k, v in drivers.items():
        out.append(f"- {k}: {v}")
    out += [f"- volume: {label} ({dims[0]}x{dims[1]}x{dims[2]}, spacing {spacing})",
            f"- view: orthographic, straight down -z (yaw 0, pitch 0), {a.width}x{a.height}, {a.samples} samples across the largest axis "
            f"(step {1.0 / a.samples:.5f} of it), TF transparent below 0.15 ({shown(a.tf_path)}), Blinn-Phong headlight "
            f"(ambient {AMBIENT}, diffuse {DIFFUSE}, specular {SPECULAR}, shininess {SHININESS:.0f})",
            f"- figures: wall time per frame, median of {a.frames} after one untimed frame (voltex: its submit-to-fence median of "
            f"{a.frames + 1} frames, its first included, as `voltex render --frames {a.frames + 1}` prints it); "
            "VTK: Render() + WaitForCompletion(); pygfx: canvas.draw() (includes the read-back)",
            "- voltex's rows that set neither `gradient` nor `gradient_storage` use the scene default `gradient_storage = \"auto\"`: first-hit iso reads "
            "a scalar texture and the stored gradient's own texture at the hit (as the `separate` rows), the composites the "
            "interleaved RGBA texel; so the plain and `separate` iso rows are the same configuration",
            f"- rounds: {a.rounds}" + ("" if a.rounds == 1 else
                " (every renderer once a round, each round in the reverse order of the one before; a figure is the median of "
                "its rounds' medians, a ratio is given for each round and meets its goal only if it does in every round)"),
            f"- idle: each renderer started once the 1-minute load average was below {a.idle_load} per core ({a.idle_load * (os.cpu_count() or 1):.2f}) "
            f"and the CPUs were busy less than {a.idle_load:.0%} of the 2 s before; "
            "the load at each start is in the detail table", ""]
    return out


def peers(a, spec, label, dims, spacing):
    only = set(a.only.split(",")) if a.only else None
    results = {}
    drivers = {}
    stopped = None
    jobs = [(key, kind, how, col) for key, _, kind, how, cols in ROWS if not only or key in only for col in cols]
    rounds = {}  # (key, col) -> that run's result in each round so far
    for rnd in range(a.rounds):
        for key, kind, how, col in (jobs if rnd % 2 == 0 else jobs[::-1]):
            name = f"{key}-{col}"
            if stopped:
                break
            try:
                load = wait_idle(a, name)
            except Fail as e:
                stopped = str(e)  # report what was measured, then fail
                break
            print(f"peers: {name} (load {load['load1']:.2f}, round {rnd + 1} of {a.rounds})", file=sys.stderr)
            if kind == "voltex":
                r = run_voltex(spec, col, how, a, name, how.get("sets", ()))
                drivers["voltex"] = r["driver"]
            else:
                r = run_worker(a, kind, how, col, spec, name)
                drivers["VTK" if kind == "vtk" else "pygfx"] = f"{r['version']}; {r['driver']}"
            r["load"] = load
            r["load_end"] = os.getloadavg()[0]
            rounds.setdefault((key, col), []).append(r)
            print(f"peers: {name}: {r['median']:.1f} ms (min {r['min']:.1f}, max {r['max']:.1f}), coverage "
                  f"{r['stats']['coverage']:.3f}, mean {['%.3f' % m for m in r['stats']['mean']]}", file=sys.stderr)
    # A run over its rounds: the median of their medians, the extremes of their frames, the
    # first round's image, idle only if every round started idle.
    for k, rs in rounds.items():
        r = dict(rs[0])
        r["rounds"] = [x["median"] for x in rs]
        r["median"] = statistics.median(r["rounds"])
        r["min"] = min(x["min"] for x in rs)
        r["max"] = max(x["max"] for x in rs)
        r["load"] = {"load1": max(x["load"]["load1"] for x in rs), "busy": max(x["load"]["busy"] for x in rs),
                     "idle": all(x["load"]["idle"] for x in rs)}
        r["load_end"] = max(x["load_end"] for x in rs)
        results[k] = r

    under_load = any(not r["load"]["idle"] for r in results.values())
    title = "voltex against its peers (tools/bench/peers)"
    if under_load:
        title += ": PROOF OF FUNCTION UNDER LOAD, NOT A PERFORMANCE RESULT"
    if stopped:
        title += ": INCOMPLETE"
    out = header(a, label, dims, spacing, drivers, title)
    if stopped:
        out += [f"INCOMPLETE: {stopped}", ""]
    out += ["| renderer | " + " | ".join(c[1] for c in COLUMNS) + " |", "|---|---|---|---|"]
    for key, rowlabel, kind, how, cols in ROWS:
        if only and key not in only:
            continue
        cells = [fmt_ms(results[(key, c)]) if (key, c) in results else "-" for c, _ in COLUMNS]
        out.append(f"| {rowlabel} | " + " | ".join(cells) + " |")
    out.append("")

    def ratio(num, den, goal, what):
        if num in results and den in results:
            x = results[num]["median"] / results[den]["median"]
            # Round by round: the two runs of one round are the closest in time.
            each = [n / d for n, d in zip(results[num]["rounds"], results[den]["rounds"])]
            if results[num]["load"]["idle"] and results[den]["load"]["idle"]:
                verdict = "meets" if max(each) <= goal else "misses"
                if len(each) > 1 and verdict == "misses" and min(each) <= goal:
                    verdict = "misses (meets in some rounds only)"
            else:
                verdict = "taken under load, no verdict"
            per = "" if len(each) == 1 else f", rounds {', '.join(f'{e:.2f}' for e in each)}"
            out.append(f"- {what}: {x:.2f}x{per} (goal <= {goal}x: {verdict})")

    out.append("Ratios (the issue's goals):")
    out.append("")
    ratio(("voltex-skip", "lit"), ("vtk-fixed", "lit"), 0.5, "voltex lit composite, ERT + skipping / VTK FixedPoint shaded")
    ratio(("voltex-skip", "unlit"), ("vtk-fixed", "unlit"), 0.5, "voltex unlit composite, ERT + skipping / VTK FixedPoint unshaded")
    ratio(("voltex-plain", "iso"), ("pygfx", "iso"), 0.5, "voltex iso plain / pygfx iso")
    ratio(("voltex-skip", "iso"), ("pygfx", "iso"), 0.25, "voltex iso + skipping / pygfx iso")
    ratio(("voltex-otf-skip", "lit"), ("vtk-fixed", "lit"), 0.5,
          "voltex lit composite, scalar-only + gradient where lit, ERT + skipping / VTK FixedPoint shaded")
    ratio(("voltex-otf", "iso"), ("pygfx", "iso"), 0.5, "voltex iso, scalar-only + gradient at the hit / pygfx iso")
    ratio(("voltex-sep-skip", "lit"), ("vtk-fixed", "lit"), 0.5,
          "voltex lit composite, separate gradient texture, ERT + skipping / VTK FixedPoint shaded")
    ratio(("voltex-sep", "iso"), ("pygfx", "iso"), 0.5, "voltex iso, separate gradient texture / pygfx iso")
    ratio(("voltex-otf-skip", "iso"), ("pygfx", "iso"), 0.25,
          "voltex iso, scalar-only + gradient at the hit, skipping / pygfx iso")
    out.append("")
    out.append("Every figure against VTK FixedPoint of its column (composite) or pygfx (iso):")
    out.append("")
    for (key, col), r in results.items():
        den = ("vtk-fixed", col) if col != "iso" else ("pygfx", "iso")
        if den in results and den != (key, col):
            out.append(f"- {key} {col}: {r['median'] / results[den]['median']:.2f}x")
    out.append("")

    # image checks
    out.append(f"Image checks against voltex plain of the same column: coverage (share of pixels whose largest channel "
               f"exceeds {COVER_LEVEL * 255:.0f}/255) and mean colour over all pixels (over black, 0-1). Bounds: voltex "
               f"|d coverage| <= {BOUNDS['voltex']['coverage']}, |d mean| <= {BOUNDS['voltex']['mean']} a channel; peers (other "
               f"shading models) |d coverage| <= {BOUNDS['peer']['coverage']}, |d mean| <= {BOUNDS['peer']['mean']}.")
    out.append("")
    out.append("| run | median (min-max) ms | rounds' medians ms | load at start (1 min, busy share), at end | coverage | mean RGB | d coverage | max d mean | agrees |")
    out.append("|---|---|---|---|---|---|---|---|---|")
    bad = []
    for (key, col), r in results.items():
        ref = results.get(("voltex-plain", col))
        kind = "voltex" if key.startswith("voltex") else "peer"
        if ref is None or ref is r:
            dcs, dms, ag = "-", "-", "reference" if ref is r else "no reference run"
        else:
            ok, dc, dm, _ = compare(ref, r, kind)
            dcs, dms, ag = f"{dc:+.3f}", f"{dm:.3f}", "yes" if ok else "NO"
            if not ok:
                bad.append(f"{key}-{col}")
        st = r["stats"]
        out.append(f"| {key} {col} | {r['median']:.1f} ({r['min']:.1f}-{r['max']:.1f}) | {', '.join(f'{m:.1f}' for m in r['rounds'])} | {r['load']['load1']:.2f}, {r['load']['busy']:.2f}; {r['load_end']:.2f} | "
                   f"{st['coverage']:.3f} | {' '.join('%.3f' % m for m in st['mean'])} | {dcs} | {dms} | {ag} |")
    out.append("")
    out.append(f"Images, scenes and logs: {shown(a.out)}/ (one PNG per run).")
    text = "\n".join(out) + "\n"
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write(text)
    print(text)
    if stopped:
        print(f"peers: error: {stopped}", file=sys.stderr)
        return 2
    if bad:
        print(f"peers: error: images disagree beyond the stated bounds: {', '.join(bad)} (see {a.out}/*.png)", file=sys.stderr)
        return 1
    return 0


def profile(a, spec, label, dims, spacing):
    subs = {"half": max(2, a.samples // 2), "double": a.samples * 2, "hw": max(16, a.width // 2), "hh": max(16, a.height // 2),
            "dw": a.width * 2, "dh": a.height * 2}
    rows = []
    driver = "?"
    stopped = None
    for i, (what, mode, accel, sets) in enumerate(PROFILE):
        name = f"profile-{i}"
        try:
            load = wait_idle(a, f"profile: {what}")
        except Fail as e:
            if not rows:
                raise
            stopped = str(e)
            break
        sets = [s.format(**subs) for s in sets]
        r = run_voltex(spec, mode, accel, a, name, sets)
        r["load"] = load
        r["load_end"] = os.getloadavg()[0]  # the start was idle; a rise here means company
        r["spr"] = voltex_samples(a, name, sets)
        driver = r["driver"]
        rows.append((what, r))
        print(f"peers: profile: {what}: {r['median']:.1f} ms (load {load['load1']:.2f})", file=sys.stderr)
    under = any(not r["load"]["idle"] for _, r in rows)
    title = "Where voltex's time goes (tools/bench/peers --profile)"
    if under:
        title += ": UNDER LOAD, NOT A PERFORMANCE RESULT"
    if stopped:
        title += ": INCOMPLETE"
    out = header(a, label, dims, spacing, {"voltex": driver}, title)
    if stopped:
        out += [f"INCOMPLETE: {stopped}", ""]
    base = rows[0][1]["median"]
    base_spr = rows[0][1]["spr"]["mean"] * rows[0][1]["spr"]["rays"]
    out += ["Samples per ray come from the ray caster's counter in one separate, untimed frame; they and the "
            "fragment invocations are counts, independent of the clock and of the load. Beside them, what each "
            "ray's SIMD group ran (the mean of its subgroup's longest count, `subgroupMax`): a loop runs until its "
            "longest lane ends, so the time follows that count when rays diverge. Where a change skips or leaps, the "
            "look-ups of the skip map and the leap distance a ray made, and its group's most: the acceleration's own "
            "work, which the samples leave out.", "",
            "| change from the base | submit-to-fence median (min-max) ms | time vs base | GPU passes (median ms) | fragment invocations | samples per ray: mean (max), rays | SIMD group's mean (lanes) | samples vs base | look-ups per ray (group's) | load at start, at end |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for what, r in rows:
        passes = ", ".join(f"{n} {t}" for n, t in r["passes"])
        spr = r["spr"]
        looks = spr["lookups"]
        looks = "-" if looks is None else f"{looks[0]:.1f}" + ("" if looks[1] is None else f" ({looks[1]:.1f})")
        out.append(f"| {what} | {r['median']:.1f} ({r['min']:.1f}-{r['max']:.1f}) | {r['median'] / base:.2f}x | {passes} | {r['fragments']} | "
                   f"{spr['mean']:.1f} ({spr['max']}), {spr['rays']} | {spr['group']:.1f} ({spr['lanes']}) | {spr['mean'] * spr['rays'] / base_spr:.2f}x | {looks} | "
                   f"{r['load']['load1']:.2f}{'' if r['load']['idle'] else ' (under load)'}, {r['load_end']:.2f} |")
    text = "\n".join(out) + "\n"
    with open(os.path.join(a.out, "profile.md"), "w") as f:
        f.write(text)
    print(text)
    if stopped:
        print(f"peers: error: {stopped}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    main()
