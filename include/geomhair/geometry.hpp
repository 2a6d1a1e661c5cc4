#pragma once
/// \file geometry.hpp
/// The geometry area (see README.md for what it holds).
