#pragma once
/// \file diffusion.hpp
/// The diffusion area (see README.md for what it holds).
