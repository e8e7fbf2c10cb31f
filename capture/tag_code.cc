#include "capture/tag_code.h"
