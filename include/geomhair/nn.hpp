#pragma once
/// \file nn.hpp
/// The nn area: a small neural-network engine with no knowledge of hair.
///
/// Tensors (float32, contiguous, channel-last images) and their memory pool; a tensor-level
/// reverse-mode tape with no_grad inference and captured graphs; a packed SIMD GEMM; ops
/// (arithmetic with broadcasting, activations, reductions, losses, linear, matmul, softmax,
/// shapes); modules by state_dict name (linear, MLP); optimizers, schedules, clipping and EMA;
/// safetensors IO.

#include "nn/tensor.hpp"
#include "nn/gemm.hpp"
#include "nn/vmath.hpp"
#include "nn/tape.hpp"
#include "nn/ops.hpp"
#include "nn/conv.hpp"
#include "nn/norm.hpp"
#include "nn/embedding.hpp"
#include "nn/module.hpp"
#include "nn/attention.hpp"
#include "nn/optim.hpp"
#include "nn/safetensors.hpp"
