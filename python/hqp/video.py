"""Videos of scenario runs, rendered offscreen by MuJoCo's renderer (EGL
with Mesa's software OpenGL by default; MUJOCO_GL=osmesa works too) from
what `hqp run` writes beside log.csv: DIR/mujoco.xml (MuJoCo's model of
the robot, the floor and the obstacles) and DIR/frames.csv (per frame the
time, MuJoCo's qpos, the obstacles' poses, each contact's position and
the controller's force there). The targets of the tasks that track a
position (log.csv's xd_/yd_/zd_ columns: frame tasks, the centre of mass)
are drawn as small green spheres, the contact forces as orange arrows
(half a metre for the robot's weight).

Writes DIR/video.mp4 through ffmpeg where it is on PATH, else an animated
WebP (DIR/video.webp, Pillow), and DIR/still.png, the frame halfway.

Usage: python -m hqp.video DIR [--width W] [--height H]
"""
import argparse
import csv
import os
import shutil
import subprocess
import sys

import numpy as np

# MuJoCo picks its OpenGL backend when it is first imported: import this
# module first (or set MUJOCO_GL yourself) to render offscreen in-process.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])


def _read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    cols = {}
    for i, name in enumerate(head):
        try:
            cols[name] = np.array([float(r[i]) for r in body])
        except ValueError:  # a text column (status)
            continue
    return cols


def targets(log, times):
    """Per frame the targets (n x 3 arrays) of the tasks that track a position."""
    names = [k[3:] for k in log if k.startswith("xd_")]
    idx = np.clip(np.searchsorted(log["time"], times), 0, len(log["time"]) - 1)
    return {n: np.stack([log["xd_" + n][idx], log["yd_" + n][idx], log["zd_" + n][idx]], axis=1) for n in names}


def dressed(mujoco, xml_path):
    """The run's model with what a picture wants: a sky, a checkered floor, lights, a robot colour."""
    spec = mujoco.MjSpec.from_file(xml_path)
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                     rgb1=[0.55, 0.7, 0.85], rgb2=[0.1, 0.12, 0.15], width=256, height=256)
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=[0.32, 0.34, 0.36], rgb2=[0.22, 0.24, 0.26], width=512, height=512)
    grid = spec.add_material(name="grid", texrepeat=[8, 8], texuniform=True, reflectance=0.15)
    grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    spec.worldbody.add_light(name="sun", pos=[1.0, -1.0, 4.0], dir=[-0.2, 0.2, -1.0], diffuse=[0.8, 0.8, 0.8],
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=True)
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
    for g in spec.geoms:
        if g.name == "floor":
            g.material = "grid"
            g.size = [0, 0, 0.05]
    model = spec.compile()
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    for g in range(model.ngeom):  # the robot light grey-blue, the obstacles as the plant made them
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g]) or ""
        if g != floor and not body.startswith("obstacle_"):
            model.geom_rgba[g] = [0.75, 0.78, 0.85, 1.0]
    return model


class FrameRenderer:
    """MuJoCo's model of a run and a camera on it; frame(i) is an RGB image."""

    def __init__(self, run_dir, width=480, height=360, show_robot=True):
        import mujoco

        self.mj = mujoco
        self.model = dressed(mujoco, os.path.join(run_dir, "mujoco.xml"))
        self.model.vis.global_.offwidth = max(self.model.vis.global_.offwidth, width)
        self.model.vis.global_.offheight = max(self.model.vis.global_.offheight, height)
        if not show_robot:  # the empty scene: robot geoms transparent (floor and obstacles stay)
            floor = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
            for g in range(self.model.ngeom):
                body = self.model.geom_bodyid[g]
                if g != floor and not mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_BODY, body).startswith("obstacle_"):
                    self.model.geom_rgba[g, 3] = 0.0
        self.data = mujoco.MjData(self.model)
        self.frames = _read_csv(os.path.join(run_dir, "frames.csv"))
        self.times = self.frames["time"]
        nq = self.model.nq
        self.qpos = np.stack([self.frames[f"qpos{i}"] for i in range(nq)], axis=1)
        self.mocap = []
        for b in range(self.model.nbody):
            name = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_BODY, b)
            if name and name.startswith("obstacle_") and self.model.body_mocapid[b] >= 0:
                o = name[len("obstacle_"):]
                pose = np.stack([self.frames[f"{o}_{c}"] for c in ("x", "y", "z", "qw", "qx", "qy", "qz")], axis=1)
                self.mocap.append((self.model.body_mocapid[b], pose))
        # The controller's contact forces, drawn as arrows from each contact (half a metre for the robot's weight).
        names = [k[len("contact_"):-len("_px")] for k in self.frames if k.startswith("contact_") and k.endswith("_px")]
        self.contacts = [(np.stack([self.frames[f"contact_{c}_p{a}"] for a in "xyz"], axis=1),
                          np.stack([self.frames[f"contact_{c}_f{a}"] for a in "xyz"], axis=1)) for c in names]
        weight = 9.81 * float(sum(self.model.body_mass[b] for b in range(1, self.model.nbody)
                                  if self.model.body_mocapid[b] < 0))
        self.force_scale = 0.5 / max(weight, 1e-9)
        log_path = os.path.join(run_dir, "log.csv")
        self.targets = targets(_read_csv(log_path), self.times) if os.path.exists(log_path) else {}
        self.renderer = mujoco.Renderer(self.model, height, width)
        # The camera: on the box the robot's bodies sweep over the run (a sample of frames), from the
        # front-left, a little above.
        self.camera = mujoco.MjvCamera()
        mujoco.mjv_defaultFreeCamera(self.model, self.camera)
        robot = [b for b in range(1, self.model.nbody) if self.model.body_mocapid[b] < 0]
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for i in np.unique(np.linspace(0, len(self.times) - 1, 24).astype(int)):
            self.set_state(i)
            mujoco.mj_kinematics(self.model, self.data)
            pts = self.data.xpos[robot] if robot else np.zeros((1, 3))
            lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
        self.camera.lookat[:] = 0.5 * (lo + hi)
        self.camera.distance = max(1.0, 1.6 * float(np.linalg.norm(hi - lo)))
        self.camera.azimuth, self.camera.elevation = 135.0, -20.0

    def __len__(self):
        return len(self.times)

    def set_state(self, i):
        self.data.qpos[:] = self.qpos[i]
        self.data.qvel[:] = 0.0
        for mocap, pose in self.mocap:
            self.data.mocap_pos[mocap] = pose[i, :3]
            self.data.mocap_quat[mocap] = pose[i, 3:]

    def frame(self, i):
        mj = self.mj
        self.set_state(i)
        mj.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, self.camera)
        scene = self.renderer.scene
        for pts in self.targets.values():
            if scene.ngeom >= scene.maxgeom:
                break
            mj.mjv_initGeom(scene.geoms[scene.ngeom], mj.mjtGeom.mjGEOM_SPHERE, np.array([0.015, 0, 0]), pts[i],
                            np.eye(3).flatten(), np.array([0.1, 0.8, 0.2, 0.8], dtype=np.float32))
            scene.ngeom += 1
        for p, f in self.contacts:
            if scene.ngeom >= scene.maxgeom or np.linalg.norm(f[i]) < 1e-6:
                continue
            g = scene.geoms[scene.ngeom]
            mj.mjv_initGeom(g, mj.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).flatten(),
                            np.array([0.95, 0.6, 0.1, 0.9], dtype=np.float32))
            mj.mjv_connector(g, mj.mjtGeom.mjGEOM_ARROW, 0.012, p[i], p[i] + self.force_scale * f[i])
            scene.ngeom += 1
        return self.renderer.render().copy()

    def close(self):
        self.renderer.close()


def fps_of(times):
    return 1.0 / float(np.median(np.diff(times))) if len(times) > 1 else 25.0


def write_video(frames, path_base, fps):
    """RGB frames (an iterable of H x W x 3 uint8) to path_base.mp4 (ffmpeg) or .webp (Pillow); returns the path."""
    ffmpeg = shutil.which("ffmpeg")
    frames = iter(frames)
    first = next(frames)
    h, w = first.shape[:2]
    if ffmpeg:
        path = path_base + ".mp4"
        cmd = [ffmpeg, "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
               "-r", f"{fps:.6g}", "-i", "-", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "23", path]
        with subprocess.Popen(cmd, stdin=subprocess.PIPE) as p:
            p.stdin.write(first.tobytes())
            for f in frames:
                p.stdin.write(f.tobytes())
            p.stdin.close()
            if p.wait() != 0:
                raise RuntimeError(f"ffmpeg failed writing {path}")
        return path
    from PIL import Image

    path = path_base + ".webp"
    images = [Image.fromarray(first)] + [Image.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0,
                   quality=70, method=4)
    return path


def render(run_dir, width=480, height=360, progress=True):
    """Renders DIR's frames; returns (video path, still path)."""
    from PIL import Image

    r = FrameRenderer(run_dir, width, height)
    n = len(r)

    def frames():
        for i in range(n):
            if progress and i % 250 == 0:
                print(f"  video {run_dir}: frame {i} / {n}", flush=True)
            yield r.frame(i)

    try:
        video = write_video(frames(), os.path.join(run_dir, "video"), fps_of(r.times))
        still = os.path.join(run_dir, "still.png")
        Image.fromarray(r.frame(n // 2)).save(still)
    finally:
        r.close()
    return video, still


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--width", type=int, default=480)
    ap.add_argument("--height", type=int, default=360)
    a = ap.parse_args(argv)
    if not os.path.exists(os.path.join(a.dir, "frames.csv")):
        print(f"{a.dir}: no frames.csv (run `hqp run` without --no-video)", file=sys.stderr)
        return 2
    video, still = render(a.dir, a.width, a.height)
    print("wrote", video, "and", still)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
