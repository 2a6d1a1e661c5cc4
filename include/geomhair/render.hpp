#pragma once
/// \file render.hpp
/// The render area (see README.md for what it holds).
