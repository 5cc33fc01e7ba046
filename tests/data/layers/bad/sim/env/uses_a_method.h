// Fixture of the layer check: sim/ must not include methods/.
#pragma once
#include "methods/motion/dataset.h"
