/* Medial-axis thinning's inner loop (robocodraw/strokes/thinning.py), loaded with ctypes.
 *
 * Pixels are visited in the given order (increasing distance to the background); each one is
 * kept or deleted by a 512-entry table indexed by its 3x3 neighbourhood as it stands at that
 * moment (bit k = pixel k in reading order, bit 4 the pixel itself), so a deletion is seen by
 * every later visit. This is the loop of scikit-image's medial_axis, written anew. */

#include <stdint.h>

int64_t rc_thin_loop(uint8_t *image, int64_t height, int64_t width, const int64_t *rows, const int64_t *cols,
                     const int64_t *order, int64_t count, const uint8_t *table)
{
    int64_t deleted = 0;
    for (int64_t k = 0; k < count; k++) {
        const int64_t p = order[k];
        const int64_t y = rows[p], x = cols[p];
        if (y < 0 || y >= height || x < 0 || x >= width)
            return -1;
        int index = 16;
        const uint8_t *row = image + y * width;
        if (y > 0) {
            const uint8_t *up = row - width;
            if (x > 0 && up[x - 1]) index += 1;
            if (up[x]) index += 2;
            if (x < width - 1 && up[x + 1]) index += 4;
        }
        if (x > 0 && row[x - 1]) index += 8;
        if (x < width - 1 && row[x + 1]) index += 32;
        if (y < height - 1) {
            const uint8_t *down = row + width;
            if (x > 0 && down[x - 1]) index += 64;
            if (down[x]) index += 128;
            if (x < width - 1 && down[x + 1]) index += 256;
        }
        image[y * width + x] = table[index];
        deleted += table[index] == 0;
    }
    return deleted;
}
