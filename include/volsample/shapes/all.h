// All geometric primitives of volsample.
#pragma once

#include "volsample/shapes/box.h"
#include "volsample/shapes/capsule.h"
#include "volsample/shapes/cone.h"
#include "volsample/shapes/csg.h"
#include "volsample/shapes/cylinder.h"
#include "volsample/shapes/disk.h"
#include "volsample/shapes/intervals.h"
#include "volsample/shapes/polygon.h"
#include "volsample/shapes/sphere.h"
#include "volsample/shapes/torus.h"
#include "volsample/shapes/transformed.h"
