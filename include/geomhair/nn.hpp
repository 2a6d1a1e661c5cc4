#pragma once
/// \file nn.hpp
/// The nn area (see README.md for what it holds).
