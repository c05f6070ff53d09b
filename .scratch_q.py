import numpy as np, torch
from pipeline.agents.dqn import load_q_net
from pipeline.arena.episodes import make_arena_batch
from pipeline.arena.torchrl_env import ObsTransform
for d in ["/tmp/dqn-wall_hole-0","/tmp/dqA"]:
    net, meta = load_q_net(d)
    b = make_arena_batch(meta["arena"], copies=64)
    rng = np.random.default_rng(0)
    obs = b.reset(np.arange(64), b.sample_starts(rng, 64))
    T = ObsTransform.from_dict(meta["obs_transform"])
    qs=[]
    for t in range(200):
        q = net(torch.from_numpy(T(obs))).detach().numpy()
        qs.append(q)
        out = b.step(rng.integers(0,3,64))
        obs = out.obs
        done = np.flatnonzero(out.terminated|out.truncated)
        if len(done): obs = b.reset(done, b.sample_starts(rng, len(done)))
    qs=np.array(qs); print(d, qs.min(), qs.max(), np.percentile(qs,[5,50,95]))
