// trbvh: fast construction of high-quality BVHs after Karras & Aila, "Fast Parallel Construction of
// High-Quality Bounding Volume Hierarchies" (HPG 2013).
#pragma once

#include "trbvh/build.hpp"
#include "trbvh/bvh.hpp"
#include "trbvh/config.hpp"
#include "trbvh/mesh.hpp"
#include "trbvh/trace.hpp"
#include "trbvh/valid_triangles.hpp"
