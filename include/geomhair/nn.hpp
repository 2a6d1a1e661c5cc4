#pragma once
/// \file nn.hpp
/// The nn area: a small neural-network engine with no knowledge of hair.
///
/// Tensors (float32, contiguous, channel-last images) and their memory pool; a tensor-level
/// reverse-mode tape with no_grad inference and captured graphs; a packed SIMD GEMM; ops
/// (arithmetic with broadcasting, activations, reductions, losses, linear, matmul, softmax,
/// shapes, convolutions, pooling, upsampling, norms, attention, embeddings); modules by
/// state_dict name (linear, conv, norms, MLP, modulated SIREN, conditional U-Net, TEED);
/// optimizers, schedules, clipping and EMA; safetensors IO; AutoDiffScalar helpers that feed
/// per-point gradients into the tape.

#include "nn/attention.hpp"
#include "nn/autodiff.hpp"
#include "nn/conv.hpp"
#include "nn/embedding.hpp"
#include "nn/gemm.hpp"
#include "nn/layers.hpp"
#include "nn/module.hpp"
#include "nn/norm.hpp"
#include "nn/ops.hpp"
#include "nn/optim.hpp"
#include "nn/safetensors.hpp"
#include "nn/sampling.hpp"
#include "nn/siren.hpp"
#include "nn/tape.hpp"
#include "nn/teed.hpp"
#include "nn/tensor.hpp"
#include "nn/unet.hpp"
#include "nn/vmath.hpp"
