#pragma once
/// \file strands.hpp
/// The strands area (see README.md for what it holds).
