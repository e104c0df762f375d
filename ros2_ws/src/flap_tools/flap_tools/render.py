"""`flap render RUN [--out DIR] [--forces] [--robot NAME] [--fps F] [--duration S] [--start S]`.

MuJoCo offscreen rendering (OSMesa by default: MUJOCO_GL=osmesa unless set; EGL works too) of the
robot along a logged trajectory: PNG snapshots and an animated GIF (Pillow) in DIR (default RUN's
folder /render). The robot is the MuJoCo model of flap_sim.robot (build_model); each frame sets the
free joint from the logged pose (/flap/ground_truth/odom if present, else /flap/pose) and the hinge
joints from /flap/joint_states (by joint name); a log without joint states (a real flight) gets the
crank stroke from the flap_frequency command (phi = A sin(theta) + mean, theta' = 2 pi f) and the wing
pitch / rudder from the bias and rudder commands. --forces draws one arrow per blade element from
/flap/aero/elements (at the strip's centre of pressure, world frame, length arrow_m_per_n per newton of
the strip's total force). Sizes, frame rate and arrow scale: config/analysis.yaml (render).
"""
from __future__ import annotations

import os

os.environ.setdefault('MUJOCO_GL', 'osmesa')     # before mujoco is imported anywhere in this process

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def frame_times(t_start_s: float, t_end_s: float, fps: float, duration_max_s: float) -> np.ndarray:
    """Frame instants (s from the first message): fps over [t_start, min(t_end, t_start + duration_max)]."""
    t1 = min(t_end_s, t_start_s + duration_max_s)
    n = max(1, int(np.floor((t1 - t_start_s) * fps + 1e-9)) + 1)
    return t_start_s + np.arange(n) / fps


def _nearest(t_src: np.ndarray, t: float) -> int:
    i = int(np.searchsorted(t_src, t))
    if i <= 0:
        return 0
    if i >= len(t_src):
        return len(t_src) - 1
    return i if abs(t_src[i] - t) < abs(t_src[i - 1] - t) else i - 1


def joint_targets(robot, run, t: float) -> dict:
    """{joint name: angle (rad)} at time t (s) for the hinge joints, from joint states or commands."""
    from flap_tools.analysis.metrics import stroke_phase
    from flap_msgs_py import contract as C
    out = {}
    if run.joint_states:
        for name, s in run.joint_states.items():
            out[name] = float(s['position'][_nearest(s.t_s, t)])
        return out
    cmd = run.commands

    def value(name, default=0.0):
        s = cmd.get(name)
        return default if s is None or not len(s) else float(s['value'][max(0, np.searchsorted(s.t_s, t, 'right') - 1)])

    for c in robot.cranks:
        f = cmd.get(c.command) or cmd.get(C.JOINT_FLAP_FREQUENCY)
        theta = 0.0
        if f is not None and len(f):
            theta = 2 * np.pi * float(stroke_phase(np.array([t]), f.t_s, np.maximum(f['value'], 0.0))[0])
        phi = c.amplitude_rad * np.sin(theta) + c.mean_rad
        for cj in c.joints:
            out[cj.joint] = cj.sign * phi + cj.offset_rad
    servo_cmd = {s.name: value(s.command, s.initial) for s in robot.servos}
    for h in robot.passive_hinges:
        out[h.joint] = h.bias_sign * servo_cmd.get(h.bias_servo, 0.0)
    for s in robot.servos:
        if s.kind == 'position':
            out[s.joint] = servo_cmd[s.name]
    return out


def render_run(path, out_dir=None, forces: bool = False, robot_name=None, fps: float | None = None,
               duration_s: float | None = None, start_s: float | None = None, config=None) -> dict:
    """Render a bag; returns {'frames', 'snapshots': [png paths], 'gif', 'out_dir', 'times_s'}."""
    import mujoco
    from PIL import Image

    from flap_tools.analysis.runlog import load_run, read_elements
    from flap_tools.analysis.settings import analysis_config
    from flap_tools.analysis.summary import state_series
    from flap_tools.analysis.plots import element_components
    from flap_msgs_py import contract as C
    from flap_msgs_py.conversions import rot_to_quat

    from flap_sim.robot import build_model, load_robot

    cfg = analysis_config(config)['render']
    run = load_run(path)
    name, st = state_series(run)
    if st is None:
        raise ValueError(f'{run.path}: no /flap/pose or ground truth to render')
    robot = load_robot(robot_name)
    model = build_model(robot, ground=True, visual=True)
    # a brighter headlight than MuJoCo's default, so the thin wings read against the dark sky
    model.vis.headlight.ambient[:] = cfg['headlight_ambient']
    model.vis.headlight.diffuse[:] = cfg['headlight_diffuse']
    data = mujoco.MjData(model)
    jid = {model.joint(i).name: i for i in range(model.njnt)}
    root = f'{robot.root}_root'
    if root not in jid:
        raise ValueError(f'robot {robot.name!r}: no free joint {root!r} in the model')
    root_adr = model.jnt_qposadr[jid[root]]
    fps = cfg['fps'] if fps is None else float(fps)
    if not fps > 0:
        raise ValueError(f'--fps {fps}: give a positive frame rate')
    t0 = st.t_s[0] if start_s is None else float(start_s)
    times = frame_times(t0, float(st.t_s[-1]), fps, cfg['duration_max_s'] if duration_s is None else duration_s)
    out = Path(out_dir) if out_dir is not None else run.folder / 'render'
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob('frame_*.png'):        # snapshots of an earlier render of this run
        old.unlink()
    clouds = []
    if forces and C.AERO_ELEMENTS.name in run.topics:
        clouds = read_elements(run.path, times_s=list(times), t0_ns=run.t0_ns)
    renderer = mujoco.Renderer(model, cfg['height_px'], cfg['width_px'])
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.azimuth, cam.elevation = 0.7, 135.0, -15.0
    frames, arrows_drawn = [], 0
    try:
        for k, t in enumerate(times):
            i = _nearest(st.t_s, t)
            data.qpos[root_adr:root_adr + 3] = st['p'][i]
            q = rot_to_quat(st['R'][i])                     # x, y, z, w
            data.qpos[root_adr + 3:root_adr + 7] = [q[3], q[0], q[1], q[2]]
            for jn, ang in joint_targets(robot, run, t).items():
                if jn in jid and model.jnt_type[jid[jn]] == mujoco.mjtJoint.mjJNT_HINGE:
                    data.qpos[model.jnt_qposadr[jid[jn]]] = ang
            mujoco.mj_forward(model, data)
            cam.lookat[:] = st['p'][i]
            renderer.update_scene(data, camera=cam)
            if clouds:
                arrows_drawn += _add_arrows(renderer.scene, clouds[min(k, len(clouds) - 1)][1], cfg,
                                            element_components)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    n_snap = min(cfg['snapshots'], len(frames))
    idx = np.unique(np.linspace(0, len(frames) - 1, n_snap).round().astype(int))
    snaps = []
    for j in idx:
        p = out / f'frame_{j:04d}_t{times[j]:07.3f}s.png'
        Image.fromarray(frames[j]).save(p)
        snaps.append(str(p))
    gif = out / 'render.gif'
    imgs = [Image.fromarray(f) for f in frames]
    imgs[0].save(gif, save_all=True, append_images=imgs[1:], duration=int(round(1000 / fps)), loop=0)
    result = {'frames': len(frames), 'snapshots': snaps, 'gif': str(gif), 'out_dir': str(out),
              'times_s': [float(times[0]), float(times[-1])], 'state': name, 'robot': robot.name,
              'force_arrows': arrows_drawn}
    (out / 'render.json').write_text(json.dumps(result, indent=2) + '\n')
    return result


def _add_arrows(scene, cloud, cfg, element_components) -> int:
    """Add one arrow per strip (at its centre of pressure cop_x/y/z if logged, else at x, y, z; along
    its total force) to the scene; returns how many."""
    import mujoco
    names = cloud.dtype.names or ()
    at = 'cop_' if all(f'cop_{a}' in names for a in 'xyz') else ''
    if not all(f'{at}{a}' in names for a in 'xyz'):
        return 0
    comps = element_components(cloud)
    if not comps:
        return 0
    total = sum(comps.values())
    pos = np.stack([cloud[f'{at}{a}'].astype(float) for a in 'xyz'], axis=1)
    n = 0
    for p, f in zip(pos, total):
        if scene.ngeom >= scene.maxgeom:
            break
        tip = p + cfg['arrow_m_per_n'] * f
        if not np.all(np.isfinite(tip)) or np.linalg.norm(tip - p) < 1e-6:
            continue
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.zeros(9),
                            np.array([1.0, 0.2, 0.1, 1.0], dtype=np.float32))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, cfg['arrow_width_m'], p, tip)
        scene.ngeom += 1
        n += 1
    return n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flap render', description='offscreen rendering of a logged flight')
    ap.add_argument('run', help='bag folder or .mcap')
    ap.add_argument('--out', default=None, help='output folder (default RUN folder/render)')
    ap.add_argument('--forces', action='store_true', help='per-element force arrows from /flap/aero/elements')
    ap.add_argument('--robot', default=None, help='robot name or config (default config/robot.yaml)')
    ap.add_argument('--fps', type=float, default=None, help='frames per second (default config/analysis.yaml)')
    ap.add_argument('--duration', type=float, default=None, help='seconds to render (default config)')
    ap.add_argument('--start', type=float, default=None, help='first frame, s from the first message')
    args = ap.parse_args(argv)
    from flap_msgs_py.bag import BagError
    from flap_msgs_py.config import ConfigError
    try:
        res = render_run(args.run, args.out, forces=args.forces, robot_name=args.robot, fps=args.fps,
                         duration_s=args.duration, start_s=args.start)
    except (BagError, ConfigError, FileNotFoundError, ValueError) as exc:
        print(f'flap render: {exc}', file=sys.stderr)
        return 2
    print(f"rendered {res['frames']} frames ({res['times_s'][0]:.2f}..{res['times_s'][1]:.2f} s, robot "
          f"{res['robot']}, state {res['state']}) -> {res['gif']}")
    for p in res['snapshots']:
        print(f'  {p}')
    if args.forces:
        print(f"  force arrows drawn: {res['force_arrows']}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
