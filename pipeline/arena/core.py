"""The batched simulator: K copies of one layout in ONE PyBullet client.

Each copy has its own robot. A tick turns every robot by its action's angle, proposes a
step forward, and asks PyBullet's collision detection (one ``performCollisionDetection``
and one ``getContactPoints`` for all K robots, then ``getClosestPoints`` for each pair
listed as penetrating, which answers from the current poses alone) which proposals would
overlap an obstacle; those robots keep their position (they still turn). The sensor rays
of all K robots are then cast in one ``rayTestBatch`` call. Poses and observations are
numpy arrays in the copy's own coordinates (every copy sees the same layout, shifted far
apart in the world).

Culling (``BatchedArena.cull``, on by default): PyBullet is asked only what it could answer
with a hit. Every obstacle is held by a rectangle (a cylinder by its square, a wall by its
own rectangle) grown by ``CULL_PAD``; a ray that meets none of them is not cast and reads
the full range, and a robot whose proposed centre lies outside all of them grown by its
radius is neither moved in PyBullet nor queried for contacts (its body waits at its last
checked pose, which touches nothing). The test costs numpy time, so it runs only for
queries about at least ``CULL_MIN_ROBOTS`` robots at once (measured break-even: about 30).
Every reading is PyBullet's answer for its ray, and readings and motions are the same with
culling off, bit for bit (tests/test_sensors.py, tests/test_motion.py); only the time
differs (``python -m pipeline.bench sim`` prints the ratio; ``docs/benchmarks.md`` has the
figures).

Collision groups (see ``docs/design.md``, simulator facts and traps): robots (group
``ROBOT_GROUP``) meet obstacles (``OBSTACLE_GROUP``) but never each other, obstacles never
each other. Bullet tests a ray
(group 1 = ``RAY_GROUP``, mask ``OBSTACLE_GROUP`` here) against a body when
``body.group & ray.mask`` and ``ray.group & body.mask`` are both non-zero: rays hit
obstacles and pass through robots, so they can start at the robot centre.
"""

import ctypes
import os
import sys
import time
from operator import itemgetter

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from pipeline.arena.layout import Layout
from pipeline.arena.robot import RobotSpec, light_sensor, propose_moves

#: Collision groups. A PyBullet ray belongs to group 1 (Bullet's DefaultFilter) and hits the
#: bodies whose group is in its mask and whose mask holds group 1.
RAY_GROUP, OBSTACLE_GROUP, ROBOT_GROUP = 1, 2, 4
OBSTACLE_HEIGHT = 0.4
_IDENTITY = (0.0, 0.0, 0.0, 1.0)
#: Margin (m) of the culling rectangles: far more than the millimetre by which PyBullet's
#: shapes and ray casts differ from the layout's geometry.
CULL_PAD = 0.05
CULL_MIN_ROBOTS = 32
#: How many answers of the exact overlap check a client keeps before it starts afresh.
MAX_KNOWN_OVERLAPS = 200_000


def connect_direct() -> BulletClient:
    """A ``p.DIRECT`` client, without the ``argv[0]=`` line PyBullet's C code prints.

    PyBullet prints it on the process's standard output at every connect, so a command
    that builds many arenas (a suite score, a search) would print it once per layout.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            try:
                return BulletClient(connection_mode=p.DIRECT)
            finally:
                ctypes.CDLL(None).fflush(None)  # C's buffer, while it still goes to null
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class BatchedArena:
    """K arena copies and their robots in one ``BulletClient(p.DIRECT)``.

    Attributes:
        pose: (K, 3) float64 ``(x, y, yaw)`` per copy, in layout coordinates.
        timings: seconds spent in PyBullet calls since construction, by kind (``move``:
            placing the bodies, ``collision``: contact queries, ``rays``: the ray batch).
        cull: skip the rays and contact queries that cannot hit anything (see the module
            docstring); ``False`` asks PyBullet about every ray and every robot.

    """

    def __init__(self, layout: Layout, robot: RobotSpec, copies: int, num_threads: int = 0):
        if copies < 1:
            raise ValueError(f"arena.copies must be >= 1, got {copies}")
        self.layout, self.robot, self.copies = layout, robot, copies
        self.num_threads = num_threads
        self.client = connect_direct()
        self._cid = self.client._client  # the hot paths call pybullet directly
        self.offsets = self._offsets(copies)
        self.z = robot.radius
        self._build()
        self.pose = np.zeros((copies, 3))
        self.pose[:, :2] = [
            (layout.start.x[0] + layout.start.x[1]) / 2,
            (layout.start.y[0] + layout.start.y[1]) / 2,
        ]
        self._sensor_angles = np.asarray(robot.sensor_angles)
        self.cull = True
        self._ray_cull = layout.rectangles(CULL_PAD)
        self._body_cull = layout.rectangles(robot.radius + CULL_PAD)
        self.timings = {"move": 0.0, "collision": 0.0, "rays": 0.0}

    def _offsets(self, copies: int) -> np.ndarray:
        xmin, ymin, xmax, ymax = self.layout.boundary
        reach = self.robot.radius + self.robot.sensor_range
        spacing = max(xmax - xmin, ymax - ymin) + 2 * reach + 1.0
        cols = int(np.ceil(np.sqrt(copies)))
        k = np.arange(copies)
        return np.stack([(k % cols) * spacing, (k // cols) * spacing], axis=-1).astype(float)

    def _build(self) -> None:
        c = self.client
        c.setGravity(0, 0, 0)
        shapes = []  # (collision shape, xy, yaw, z of the centre) in layout coordinates
        for cyl in self.layout.cylinders:
            # A round obstacle is a sphere centred in the robots' plane: cut by that plane it
            # is exactly the circle, contacts with the robot's sphere are analytic, and rays
            # against it cost ~3x less than against a btCylinderShape (same ~1 mm accuracy).
            shape = c.createCollisionShape(p.GEOM_SPHERE, radius=cyl.radius)
            shapes.append((shape, cyl.centre, 0.0, self.z))
        for wall in self.layout.walls:
            half = [wall.length / 2, wall.thickness / 2, OBSTACLE_HEIGHT / 2]
            box = c.createCollisionShape(p.GEOM_BOX, halfExtents=half)
            shapes.append((box, wall.centre, wall.yaw, OBSTACLE_HEIGHT / 2))
        for off in self.offsets:
            for shape, xy, yaw, z in shapes:
                body = c.createMultiBody(
                    baseMass=0,
                    baseCollisionShapeIndex=shape,
                    basePosition=[xy[0] + off[0], xy[1] + off[1], z],
                    baseOrientation=c.getQuaternionFromEuler([0, 0, yaw]),
                    useMaximalCoordinates=True,
                )
                # Obstacles meet robots and rays, not each other: walls that join (corridor,
                # wall_hole) overlap, and those static pairs would add 16 penetrating contacts
                # per corridor copy to every tick's contact list.
                c.setCollisionFilterGroupMask(body, -1, OBSTACLE_GROUP, ROBOT_GROUP | RAY_GROUP)
        sphere = c.createCollisionShape(p.GEOM_SPHERE, radius=self.robot.radius)
        self.bodies = np.array(
            [
                c.createMultiBody(
                    baseMass=1.0,
                    baseCollisionShapeIndex=sphere,
                    basePosition=[off[0], off[1], self.z],
                    useMaximalCoordinates=True,
                )
                for off in self.offsets
            ]
        )
        for body in self.bodies:
            c.setCollisionFilterGroupMask(int(body), -1, ROBOT_GROUP, OBSTACLE_GROUP)
        self._copy_of_body = {int(b): k for k, b in enumerate(self.bodies)}
        # each robot body's world (x, y), as _move_bodies puts it
        self._at = {
            int(b): (float(x), float(y))
            for b, (x, y) in zip(self.bodies, self.offsets[:, :2], strict=True)
        }
        self._overlaps: dict[tuple[int, int, float, float], bool] = {}  # see _overlapping
        for _ in range(30):  # settle the broadphase so that ray tests run at full speed
            c.performCollisionDetection()

    def _spent(self, kind: str, t0: float) -> None:
        self.timings[kind] += time.perf_counter() - t0

    def _move_bodies(self, idx: np.ndarray, xy: np.ndarray) -> None:
        reset, cid, z = p.resetBasePositionAndOrientation, self._cid, self.z
        world = xy + self.offsets[idx]
        t0 = time.perf_counter()
        at = self._at
        for body, (x, y) in zip(self.bodies[idx].tolist(), world.tolist(), strict=True):
            reset(body, (x, y, z), _IDENTITY, physicsClientId=cid)
            at[body] = (x, y)
        self._spent("move", t0)

    def _overlapping(self, idx: np.ndarray) -> np.ndarray:
        """Bool mask over ``idx``: which robots now overlap an obstacle (PyBullet contacts).

        The contact manifolds of ``getContactPoints`` name the candidate pairs: every pair
        that penetrates now, but also pairs that penetrated at an earlier pose. A manifold
        keeps its old points, moved with the robot and measured along their old normal,
        and the broadphase drops a pair that separated only a few pairs at a time: after
        a robot was stuck at the corner of the hole in ``wall_hole``, a robot reset 2 m
        away, through the wall, still had a -2.2 m "penetration" of that corner.
        ``getClosestPoints`` computes each candidate pair afresh from the current poses,
        and only its answer counts. The obstacles never move, so its answer for a robot at
        one world position is kept (``_overlaps``): a robot pushing against a wall asks the
        same question every tick.
        """
        cid, copy_of_body, closest = self._cid, self._copy_of_body, p.getClosestPoints
        known, at = self._overlaps, self._at
        if len(known) > MAX_KNOWN_OVERLAPS:
            known.clear()
        t0 = time.perf_counter()
        p.performCollisionDetection(physicsClientId=cid)
        contacts = p.getContactPoints(physicsClientId=cid)
        candidates = {(c[1], c[2]) for c in contacts if c[8] < 0.0}  # distance < 0: penetration
        hit: set[int] = set()
        for a, b in candidates:  # a robot and an obstacle (robots only meet obstacles)
            k = copy_of_body.get(a)
            robot, other = (a, b) if k is not None else (b, a)
            k = k if k is not None else copy_of_body.get(b)
            if k is None or k in hit:
                continue
            key = (robot, other, *at[robot])
            overlaps = known.get(key)
            if overlaps is None:
                now = closest(robot, other, 0.0, physicsClientId=cid)
                overlaps = known[key] = any(c[8] < 0.0 for c in now)
            if overlaps:
                hit.add(k)
        mask = np.zeros(self.copies, dtype=bool)
        mask[list(hit)] = True
        self._spent("collision", t0)
        return mask[idx]

    def overlapping(self, idx: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """Which of the candidate poses (n, 3) for copies ``idx`` would overlap an obstacle.

        Leaves the robots where they were.
        """
        idx = np.asarray(idx)
        self._move_bodies(idx, pose[:, :2])
        bad = self._overlapping(idx)
        self._move_bodies(idx, self.pose[idx, :2])
        return bad

    def place(self, idx: np.ndarray, pose: np.ndarray) -> None:
        """Put the robots of copies ``idx`` at ``pose`` (n, 3), unchecked."""
        idx = np.asarray(idx)
        self.pose[idx] = pose
        self._move_bodies(idx, pose[:, :2])

    def _culls(self, robots: int) -> bool:
        return self.cull and robots >= CULL_MIN_ROBOTS

    def step(self, actions: np.ndarray) -> np.ndarray:
        """Apply one action per copy; returns the bool mask of robots whose move was blocked."""
        proposed = propose_moves(self.pose, np.asarray(actions), self.robot)
        near = (
            np.flatnonzero(self._body_cull.hold(proposed[:, :2]))
            if self._culls(self.copies)
            else np.arange(self.copies)
        )
        blocked = np.zeros(self.copies, dtype=bool)
        if len(near):
            self._move_bodies(near, proposed[near, :2])
            blocked[near] = self._overlapping(near)
        if blocked.any():
            proposed[blocked, :2] = self.pose[blocked, :2]
            self._move_bodies(np.flatnonzero(blocked), proposed[blocked, :2])
        self.pose = proposed
        return blocked

    def proximity(self, idx: np.ndarray | None = None) -> np.ndarray:
        """(n, n_sensors) distances from the robot surface to the first obstacle per ray.

        Args:
            idx: the copies to sense (default: all K), all cast in one ``rayTestBatch``.

        """
        idx = np.arange(self.copies) if idx is None else np.asarray(idx)
        r, reach = self.robot.radius, self.robot.radius + self.robot.sensor_range
        centre = self.pose[idx, :2]
        angles = self.pose[idx, 2:3] + self._sensor_angles  # (n, n_sensors)
        direction = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        fraction = np.ones(angles.shape)  # a miss reads the full range
        cast = np.ones(angles.shape, bool)
        if self._culls(len(idx)):
            cast = self._ray_cull.meet(centre, centre[:, None] + reach * direction)
        if cast.any():
            robot, sensor = np.nonzero(cast)
            # in world coordinates: the robot's centre, then the ray from there
            origin, target = np.full((2, len(robot), 3), self.z)
            origin[:, :2] = centre[robot] + self.offsets[idx[robot]]
            target[:, :2] = origin[:, :2] + reach * direction[robot, sensor]
            t0 = time.perf_counter()
            hits = p.rayTestBatch(
                origin,
                target,
                numThreads=self.num_threads,
                collisionFilterMask=OBSTACLE_GROUP,
                physicsClientId=self._cid,
            )
            self._spent("rays", t0)
            # a miss (body -1) reports fraction 1.0, the far end: the full range
            fraction[cast] = np.fromiter(map(itemgetter(2), hits), float, len(robot))
        return np.clip(fraction * reach - r, 0.0, self.robot.sensor_range)

    def observe(self, idx: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Observations (n, 2 + n_sensors) float32 of copies ``idx`` (default all).

        Returns:
            ``(obs, inside)``: observations and whether each robot is inside the boundary.
        """
        pose = self.pose if idx is None else self.pose[idx]
        obs = np.empty((len(pose), 2 + len(self._sensor_angles)), dtype=np.float32)
        obs[:, 0], obs[:, 1] = light_sensor(pose, self.layout.light)
        obs[:, 2:] = self.proximity(idx)
        return obs, self.layout.inside(pose[:, :2])

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if self.client is not None:
            self.client.disconnect()
            self.client = None
