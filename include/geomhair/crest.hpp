#pragma once
/// \file crest.hpp
/// The crest area (see README.md for what it holds).
