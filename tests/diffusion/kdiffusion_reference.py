#!/usr/bin/env python3
"""Reference values for geomhair's diffusion area, computed in float64 with torch.

k-diffusion is not installed here, so this script re-implements, line for line, the formulas of
crowsonkb/k-diffusion (k_diffusion/sampling.py, utils.py, layers.py) that geomhair implements,
and evaluates them on fixed inputs. Randomness is replaced by explicit values so that the C++
side can replay exactly the same draws:
  - densities take u in [0, 1] instead of torch.rand (utils.rand_* with the draw replaced),
  - samplers take their Gaussian draws from a list, consumed in order, one value per element of x.

Usage: kdiffusion_reference.py OUT.json
"""
import json
import math
import statistics
import sys

import torch

torch.set_default_dtype(torch.float64)


# ---- sampling.py -----------------------------------------------------------------------------

def append_zero(x):
    return torch.cat([x, x.new_zeros([1])])


def get_sigmas_karras(n, sigma_min, sigma_max, rho=7.):
    ramp = torch.linspace(0, 1, n)
    min_inv_rho = sigma_min ** (1 / rho)
    max_inv_rho = sigma_max ** (1 / rho)
    sigmas = (max_inv_rho + ramp * (min_inv_rho - max_inv_rho)) ** rho
    return append_zero(sigmas)


def to_d(x, sigma, denoised):
    return (x - denoised) / sigma


def get_ancestral_step(sigma_from, sigma_to, eta=1.):
    if not eta:
        return sigma_to, 0.
    sigma_up = min(sigma_to, eta * (sigma_to ** 2 * (sigma_from ** 2 - sigma_to ** 2) / sigma_from ** 2) ** 0.5)
    sigma_down = (sigma_to ** 2 - sigma_up ** 2) ** 0.5
    return sigma_down, sigma_up


class Replay:
    """Gaussian draws replayed from a list, in row-major order of x."""

    def __init__(self, values):
        self.values = values
        self.pos = 0

    def like(self, x):
        n = x.numel()
        out = torch.tensor(self.values[self.pos:self.pos + n]).reshape(x.shape)
        self.pos += n
        return out


def sample_euler(model, x, sigmas, noise, s_churn=0., s_tmin=0., s_tmax=float('inf'), s_noise=1.):
    s_in = x.new_ones([x.shape[0]])
    for i in range(len(sigmas) - 1):
        gamma = min(s_churn / (len(sigmas) - 1), 2 ** 0.5 - 1) if s_tmin <= sigmas[i] <= s_tmax else 0.
        sigma_hat = sigmas[i] * (gamma + 1)
        if gamma > 0:
            # k-diffusion draws eps on every step; only the draws used here are taken.
            eps = noise.like(x) * s_noise
            x = x + eps * (sigma_hat ** 2 - sigmas[i] ** 2) ** 0.5
        denoised = model(x, sigma_hat * s_in)
        d = to_d(x, sigma_hat, denoised)
        dt = sigmas[i + 1] - sigma_hat
        x = x + d * dt
    return x


def sample_euler_ancestral(model, x, sigmas, noise, eta=1., s_noise=1.):
    s_in = x.new_ones([x.shape[0]])
    for i in range(len(sigmas) - 1):
        denoised = model(x, sigmas[i] * s_in)
        sigma_down, sigma_up = get_ancestral_step(sigmas[i], sigmas[i + 1], eta=eta)
        d = to_d(x, sigmas[i], denoised)
        dt = sigma_down - sigmas[i]
        x = x + d * dt
        if sigmas[i + 1] > 0:
            x = x + noise.like(x) * s_noise * sigma_up
    return x


def sample_heun(model, x, sigmas, noise, s_churn=0., s_tmin=0., s_tmax=float('inf'), s_noise=1.):
    s_in = x.new_ones([x.shape[0]])
    for i in range(len(sigmas) - 1):
        gamma = min(s_churn / (len(sigmas) - 1), 2 ** 0.5 - 1) if s_tmin <= sigmas[i] <= s_tmax else 0.
        sigma_hat = sigmas[i] * (gamma + 1)
        if gamma > 0:
            eps = noise.like(x) * s_noise
            x = x + eps * (sigma_hat ** 2 - sigmas[i] ** 2) ** 0.5
        denoised = model(x, sigma_hat * s_in)
        d = to_d(x, sigma_hat, denoised)
        dt = sigmas[i + 1] - sigma_hat
        if sigmas[i + 1] == 0:
            x = x + d * dt
        else:
            x_2 = x + d * dt
            denoised_2 = model(x_2, sigmas[i + 1] * s_in)
            d_2 = to_d(x_2, sigmas[i + 1], denoised_2)
            d_prime = (d + d_2) / 2
            x = x + d_prime * dt
    return x


def sample_dpmpp_2m(model, x, sigmas):
    s_in = x.new_ones([x.shape[0]])
    sigma_fn = lambda t: t.neg().exp()
    t_fn = lambda sigma: sigma.log().neg()
    old_denoised = None
    for i in range(len(sigmas) - 1):
        denoised = model(x, sigmas[i] * s_in)
        t, t_next = t_fn(sigmas[i]), t_fn(sigmas[i + 1])
        h = t_next - t
        if old_denoised is None or sigmas[i + 1] == 0:
            x = (sigma_fn(t_next) / sigma_fn(t)) * x - (-h).expm1() * denoised
        else:
            h_last = t - t_fn(sigmas[i - 1])
            r = h_last / h
            denoised_d = (1 + 1 / (2 * r)) * denoised - (1 / (2 * r)) * old_denoised
            x = (sigma_fn(t_next) / sigma_fn(t)) * x - (-h).expm1() * denoised_d
        old_denoised = denoised
    return x


# ---- layers.py (Denoiser) --------------------------------------------------------------------

def get_scalings(sigma, sigma_data):
    c_skip = sigma_data ** 2 / (sigma ** 2 + sigma_data ** 2)
    c_out = sigma * sigma_data / (sigma ** 2 + sigma_data ** 2) ** 0.5
    c_in = 1 / (sigma ** 2 + sigma_data ** 2) ** 0.5
    return c_skip, c_out, c_in


def weighting(name, sigma, sigma_data):
    """Denoiser.weighting: the weight of the F-space loss (model_output - target)^2."""
    if name == 'karras':
        return torch.ones_like(sigma)
    if name == 'soft-min-snr':
        return (sigma * sigma_data) ** 2 / (sigma ** 2 + sigma_data ** 2) ** 2
    if name == 'snr':
        return sigma_data ** 2 / (sigma ** 2 + sigma_data ** 2)
    raise ValueError(name)


# ---- utils.py densities, with the uniform draw replaced by u -----------------------------------

def log_normal(u, loc, scale):
    # rand_log_normal is (randn * scale + loc).exp(); as a function of u that is exp(loc + scale * ppf(u)).
    # statistics.NormalDist.inv_cdf (Wichura's AS241, ~1e-16) rather than torch's icdf, whose erfinv(2u - 1)
    # loses digits in the tails.
    return torch.tensor(math.exp(loc + scale * statistics.NormalDist().inv_cdf(float(u))))


def log_logistic(u, loc, scale, min_value, max_value):
    min_value = torch.as_tensor(min_value, dtype=torch.float64)
    max_value = torch.as_tensor(max_value, dtype=torch.float64)
    min_cdf = min_value.log().sub(loc).div(scale).sigmoid()
    max_cdf = max_value.log().sub(loc).div(scale).sigmoid()
    u = u * (max_cdf - min_cdf) + min_cdf
    return u.logit().mul(scale).add(loc).exp()


def log_uniform(u, min_value, max_value):
    min_value = math.log(min_value)
    max_value = math.log(max_value)
    return (u * (max_value - min_value) + min_value).exp()


def v_diffusion(u, sigma_data, min_value, max_value):
    min_cdf = math.atan(min_value / sigma_data) * 2 / math.pi
    max_cdf = math.atan(max_value / sigma_data) * 2 / math.pi
    u = u * (max_cdf - min_cdf) + min_cdf
    return torch.tan(u * math.pi / 2) * sigma_data


def cosine_interpolated(u, image_d, noise_d_low, noise_d_high, sigma_data, min_value, max_value):
    def logsnr_schedule_cosine(t, logsnr_min, logsnr_max):
        t_min = math.atan(math.exp(-0.5 * logsnr_max))
        t_max = math.atan(math.exp(-0.5 * logsnr_min))
        return -2 * torch.log(torch.tan(t_min + t * (t_max - t_min)))

    def logsnr_schedule_cosine_shifted(t, image_d, noise_d, logsnr_min, logsnr_max):
        shift = 2 * math.log(noise_d / image_d)
        return logsnr_schedule_cosine(t, logsnr_min - shift, logsnr_max - shift) + shift

    def logsnr_schedule_cosine_interpolated(t, image_d, noise_d_low, noise_d_high, logsnr_min, logsnr_max):
        logsnr_low = logsnr_schedule_cosine_shifted(t, image_d, noise_d_low, logsnr_min, logsnr_max)
        logsnr_high = logsnr_schedule_cosine_shifted(t, image_d, noise_d_high, logsnr_min, logsnr_max)
        return torch.lerp(logsnr_low, logsnr_high, t)

    logsnr_min = -2 * math.log(min_value / sigma_data)
    logsnr_max = -2 * math.log(max_value / sigma_data)
    logsnr = logsnr_schedule_cosine_interpolated(u, image_d, noise_d_low, noise_d_high, logsnr_min, logsnr_max)
    return torch.exp(-logsnr / 2) * sigma_data


# ---- an exact denoiser: isotropic Gaussian mixture ----------------------------------------------

def gmm_denoiser(means, stds, weights):
    means = torch.tensor(means)
    stds = torch.tensor(stds)
    weights = torch.tensor(weights)
    d = means.shape[1]

    def model(x, sigma):
        var = stds[None, :] ** 2 + sigma[:, None] ** 2                     # B x K
        diff = x[:, None, :] - means[None, :, :]                           # B x K x d
        logp = torch.log(weights)[None, :] - 0.5 * (diff ** 2).sum(-1) / var - 0.5 * d * torch.log(var)
        r = torch.softmax(logp, dim=1)                                     # B x K
        a = stds[None, :] ** 2 / var                                       # B x K
        m = means[None, :, :] + a[:, :, None] * diff                       # B x K x d
        return (r[:, :, None] * m).sum(1)
    return model


def main():
    out = {}

    karras = []
    for n, lo, hi, rho in [(10, 0.002, 80., 7.), (2, 0.5, 80., 7.), (2, 0.5, 0.5, 7.), (1, 0.5, 3., 7.),
                           (7, 0.01, 10., 3.), (10000, 0.5, 80., 7.)]:
        s = get_sigmas_karras(n, lo, hi, rho)
        karras.append({'n': n, 'sigma_min': lo, 'sigma_max': hi, 'rho': rho, 'sigmas': s.tolist()})
    out['karras'] = karras

    steps = []
    for a, b, eta in [(80., 0.5, 1.), (80., 0.5, 0.5), (1.3, 1.1, 1.), (0.5, 0.0, 1.), (2., 1., 0.), (2., 1., 3.)]:
        down, up = get_ancestral_step(torch.tensor(a), torch.tensor(b), eta)
        steps.append({'from': a, 'to': b, 'eta': eta, 'down': float(down), 'up': float(up)})
    out['ancestral'] = steps

    scal = []
    for sigma, sd in [(1., 0.5), (0.002, 0.5), (80., 0.5), (3.7, 1.), (0.3, 0.25)]:
        s = torch.tensor(sigma)
        c_skip, c_out, c_in = get_scalings(s, sd)
        row = {'sigma': sigma, 'sigma_data': sd, 'c_skip': float(c_skip), 'c_out': float(c_out),
               'c_in': float(c_in), 'c_noise': float(s.log() / 4)}
        for name in ['karras', 'soft-min-snr', 'snr']:
            row['weight_f_' + name] = float(weighting(name, s, sd))
        scal.append(row)
    out['scalings'] = scal

    us = [0.0, 1e-6, 0.01, 0.25, 0.5, 0.75, 0.99, 1 - 1e-6]
    dens = []
    def add(name, params, fn, u_values=us):
        vals = [float(fn(torch.tensor(u))) for u in u_values]
        dens.append({'name': name, 'params': params, 'u': u_values, 'sigma': vals})
    add('lognormal', {'p_mean': -1.2, 'p_std': 1.2}, lambda u: log_normal(u, -1.2, 1.2), us[1:-1])
    add('lognormal', {'p_mean': 0.3, 'p_std': 0.7}, lambda u: log_normal(u, 0.3, 0.7), us[1:-1])
    # JSON has no infinity: 'max': None is the untruncated density.
    add('loglogistic', {'loc': math.log(0.5), 'scale': 0.5, 'min': 0.0, 'max': None},
        lambda u: log_logistic(u, math.log(0.5), 0.5, 0.0, float('inf')), us[1:-1])
    add('loglogistic', {'loc': -0.4, 'scale': 0.8, 'min': 0.01, 'max': 50.0},
        lambda u: log_logistic(u, -0.4, 0.8, 0.01, 50.0))
    add('loguniform', {'min': 0.002, 'max': 80.0}, lambda u: log_uniform(u, 0.002, 80.0))
    add('v-diffusion', {'sigma_data': 0.5, 'min': 1e-3, 'max': 1e3}, lambda u: v_diffusion(u, 0.5, 1e-3, 1e3))
    add('v-diffusion', {'sigma_data': 1.0, 'min': 0.0, 'max': 1e300}, lambda u: v_diffusion(u, 1.0, 0.0, 1e300), us[:-1])
    for p in [(32, 32, 32, 0.5, 1e-3, 1e3), (64, 32, 64, 0.5, 1e-3, 1e3), (128, 32, 128, 1.0, 0.002, 120.0),
              (16, 8, 48, 0.7, 0.01, 80.0)]:
        add('cosine-interpolated',
            {'image_d': p[0], 'noise_d_low': p[1], 'noise_d_high': p[2], 'sigma_data': p[3], 'min': p[4], 'max': p[5]},
            lambda u, p=p: cosine_interpolated(u, *p))
    out['densities'] = dens

    # Samplers on a 2-D, three-component mixture with replayed noise.
    gm = {'means': [[-1.0, 0.5], [1.5, -0.25], [0.25, 2.0]], 'stds': [0.3, 0.6, 0.45], 'weights': [0.5, 0.3, 0.2]}
    model = gmm_denoiser(gm['means'], gm['stds'], gm['weights'])
    gen = torch.Generator().manual_seed(1234)
    noise_values = torch.randn(4000, generator=gen).tolist()
    x0 = (torch.randn(5, 2, generator=gen) * 20.0)
    sigmas = get_sigmas_karras(12, 0.01, 20.0)
    runs = []
    def run(name, params, fn):
        noise = Replay(noise_values)
        x = fn(noise)
        runs.append({'sampler': name, 'params': params, 'x': x.tolist(), 'noise_used': noise.pos})
    run('euler', {}, lambda nz: sample_euler(model, x0.clone(), sigmas, nz))
    run('euler', {'s_churn': 2.0, 's_tmin': 0.05, 's_tmax': 10.0, 's_noise': 1.003},
        lambda nz: sample_euler(model, x0.clone(), sigmas, nz, 2.0, 0.05, 10.0, 1.003))
    run('euler-ancestral', {'eta': 1.0, 's_noise': 1.0}, lambda nz: sample_euler_ancestral(model, x0.clone(), sigmas, nz))
    run('euler-ancestral', {'eta': 0.6, 's_noise': 0.9},
        lambda nz: sample_euler_ancestral(model, x0.clone(), sigmas, nz, 0.6, 0.9))
    run('heun', {}, lambda nz: sample_heun(model, x0.clone(), sigmas, nz))
    run('heun', {'s_churn': 40.0, 's_tmin': 0.05, 's_tmax': 50.0, 's_noise': 1.003},
        lambda nz: sample_heun(model, x0.clone(), sigmas, nz, 40.0, 0.05, 50.0, 1.003))
    run('dpmpp-2m', {}, lambda nz: sample_dpmpp_2m(model, x0.clone(), sigmas))
    out['sampler_case'] = {'mixture': gm, 'x0': x0.tolist(), 'sigmas': sigmas.tolist(), 'noise': noise_values,
                           'runs': runs}

    # The exact denoiser itself at a few points.
    xs = torch.tensor([[0.1, -0.3], [3.0, 1.0], [-2.0, 2.5]])
    sig = torch.tensor([0.05, 1.0, 7.5])
    out['mixture_denoise'] = {'x': xs.tolist(), 'sigma': sig.tolist(), 'denoised': model(xs, sig).tolist()}

    with open(sys.argv[1], 'w') as f:
        json.dump(out, f, allow_nan=False)


if __name__ == '__main__':
    main()
