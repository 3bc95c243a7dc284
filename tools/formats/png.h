/* Minimal PNG writer: 8-bit grey or RGB, deflate in stored blocks (no
 * compression library needed). */
#ifndef GF_TOOLS_PNG_H
#define GF_TOOLS_PNG_H
#include <stddef.h>
#include <stdint.h>
/* channels 1 (grey) or 3 (RGB); rows top to bottom. Writes through a
 * temporary file and a rename. Returns 0, or -1 with a message in err. */
int png_write(const char *path, const uint8_t *pix, int w, int h, int channels, char *err, size_t errlen);
/* the same with ntext tEXt chunks (keyword key[k], 1 to 79 Latin-1
 * characters, and text val[k]) before the image data */
int png_write_text(const char *path, const uint8_t *pix, int w, int h, int channels, int ntext,
                   const char *const *key, const char *const *val, char *err, size_t errlen);
#endif
