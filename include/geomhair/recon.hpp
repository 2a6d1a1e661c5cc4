#pragma once
/// \file recon.hpp
/// The recon area (see README.md for what it holds).
