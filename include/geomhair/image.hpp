#pragma once
/// \file image.hpp
/// The image area (see README.md for what it holds).
