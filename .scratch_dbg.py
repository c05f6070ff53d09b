import numpy as np, torch, logging
import pipeline.agents.dqn_train as T
from pipeline.agents.dqn import DQNConfig
from pipeline.config import load_group
from pipeline.arena.episodes import make_arena_batch
orig = T.grad_step
count = [0]
def grad_step(learner, cfg):
    count[0] += 1
    sample = learner.buffer.sample()
    r = sample["next","reward"].clone()
    sample.set(("next", "reward"), r * cfg.loss_reward_scale)
    out = learner.loss(sample)
    loss = out["loss"]
    if loss.item() > 0.5 or count[0] % 2000 == 0:
        with torch.no_grad():
            q = learner.net(sample["observation"])
            qn = learner.net(sample["next","observation"])
        print(count[0], "loss", loss.item(), "q range", q.min().item(), q.max().item(), "qnext", qn.min().item(), qn.max().item(),
              "r", torch.unique(r).tolist(), "obs max", sample["observation"].abs().max().item(), sample["next","observation"].abs().max().item(), flush=True)
    learner.optim.zero_grad(); loss.backward()
    torch.nn.utils.clip_grad_norm_(learner.loss.parameters(), cfg.optim_max_grad_norm)
    learner.optim.step(); learner.target.step()
    return float(loss.detach())
T.grad_step = grad_step
spec = load_group("agent","dqn"); spec["total_steps"]=200000; spec["select_episodes"]=0; spec["checkpoint"]["every_steps"]=0
cfg = DQNConfig.from_dict(spec)
arena = load_group("arena","wall_hole")
b = make_arena_batch(arena, copies=8)
from pathlib import Path
T.train_dqn(cfg, b, {"arena":arena,"robot":load_group("robot","default"),"rf":load_group("rf","universal")}, 0, Path("/tmp/dbg"), False, {})
