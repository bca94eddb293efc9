"""Plain PyTorch eager SAC update, written as Stable-Baselines3 2.x writes it
(actor forward, alpha step, no-grad target, critic step, actor step through
the updated critics, Polyak loop), for calibrating `waymaker bench sac` on a
busy machine: run it right before and after the Rust benchmark with the same
thread count and compare ratios.

Usage: .venv/bin/python plugins/sac/scripts/pytorch_eager_reference.py [threads] [seconds]
Prints one JSON line per hidden size.
"""
import json
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F

threads = int(sys.argv[1]) if len(sys.argv) > 1 else 2
seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 2.0
torch.set_num_threads(threads)
torch.manual_seed(0)
OBS, ACT, B = 20, 4, 256


def mlp(i, h, o):
    return nn.Sequential(nn.Linear(i, h[0]), nn.ReLU(), nn.Linear(h[0], h[1]), nn.ReLU(), nn.Linear(h[1], o))


class Actor(nn.Module):
    def __init__(self, h):
        super().__init__()
        self.latent = nn.Sequential(nn.Linear(OBS, h[0]), nn.ReLU(), nn.Linear(h[0], h[1]), nn.ReLU())
        self.mu = nn.Linear(h[1], ACT)
        self.log_std = nn.Linear(h[1], ACT)

    def forward(self, obs):
        z = self.latent(obs)
        mean, log_std = self.mu(z), self.log_std(z).clamp(-20, 2)
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        a = torch.tanh(u)
        logp = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.9189385332).sum(1)
        logp = logp - torch.log(1 - a ** 2 + 1e-6).sum(1)
        return a, logp.unsqueeze(1)


def bench(h):
    actor = Actor(h)
    q1, q2 = mlp(OBS + ACT, h, 1), mlp(OBS + ACT, h, 1)
    t1, t2 = mlp(OBS + ACT, h, 1), mlp(OBS + ACT, h, 1)
    t1.load_state_dict(q1.state_dict()); t2.load_state_dict(q2.state_dict())
    critic_params = list(q1.parameters()) + list(q2.parameters())
    target_params = list(t1.parameters()) + list(t2.parameters())
    log_alpha = torch.zeros(1, requires_grad=True)
    a_opt = torch.optim.Adam(actor.parameters(), lr=3e-4)
    c_opt = torch.optim.Adam(critic_params, lr=3e-4)
    e_opt = torch.optim.Adam([log_alpha], lr=3e-4)
    n = 10_000
    obs, act = torch.randn(n, OBS), torch.rand(n, ACT) * 2 - 1
    rew, nobs, done = torch.randn(n, 1), torch.randn(n, OBS), (torch.rand(n, 1) < 0.01).float()

    def update():
        idx = torch.randint(0, n, (B,))
        o, a, r, o2, d = obs[idx], act[idx], rew[idx], nobs[idx], done[idx]
        pi, logp = actor(o)
        alpha_loss = -(log_alpha * (logp + -ACT).detach()).mean()
        e_opt.zero_grad(); alpha_loss.backward(); e_opt.step()
        alpha = log_alpha.detach().exp()
        with torch.no_grad():
            a2, logp2 = actor(o2)
            x2 = torch.cat([o2, a2], 1)
            qn = torch.min(t1(x2), t2(x2)) - alpha * logp2
            y = r + (1 - d) * 0.99 * qn
        x = torch.cat([o, a], 1)
        c_loss = 0.5 * (F.mse_loss(q1(x), y) + F.mse_loss(q2(x), y))
        c_opt.zero_grad(); c_loss.backward(); c_opt.step()
        xp = torch.cat([o, pi], 1)
        a_loss = (alpha * logp - torch.min(q1(xp), q2(xp))).mean()
        a_opt.zero_grad(); a_loss.backward(); a_opt.step()
        with torch.no_grad():
            for p, tp in zip(critic_params, target_params):
                tp.mul_(0.995).add_(p, alpha=0.005)

    for _ in range(20):
        update()
    rates = []
    for _ in range(3):
        start, k = time.perf_counter(), 0
        while time.perf_counter() - start < seconds:
            update(); k += 1
        rates.append(k / (time.perf_counter() - start))
    print(json.dumps({"impl": "pytorch_eager_sb3_style", "hidden": h, "batch": B, "threads": threads,
                      "updates_per_s": max(rates), "updates_per_s_median": sorted(rates)[1]}))


for h in ([256, 256], [64, 64]):
    bench(h)
