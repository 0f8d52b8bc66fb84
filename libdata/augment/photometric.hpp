#pragma once
// The photometric steps of the MoCo v3 recipe on 8-bit RGB images (CV_8UC3, RGB order), in
// place. They follow PIL's ImageEnhance / ImageOps, which moco-v3 applies (its transforms run on
// PIL images): blends are computed in float and truncated towards zero, then clamped to [0, 255].
#include <opencv2/core.hpp>

namespace timclr::augment {

// img * factor (PIL Brightness: a blend with black).
void adjust_brightness(cv::Mat& rgb, double factor);
// A blend with the image's mean luma, rounded to an integer as PIL's Contrast does.
void adjust_contrast(cv::Mat& rgb, double factor);
// A blend with the pixel's own luma (PIL Color). Rounds instead of truncating (SIMD blend).
void adjust_saturation(cv::Mat& rgb, double factor);
// Rotates hue by `shift` turns in [-0.5, 0.5]: 8-bit HSV with H in [0, 256) as PIL's HSV mode,
// H += trunc(shift * 255) modulo 256, like torchvision's PIL path.
void adjust_hue(cv::Mat& rgb, double shift);
// ITU-R 601 luma copied into all three channels (RandomGrayscale, 3 output channels).
void to_grayscale(cv::Mat& rgb);
// Odd kernel side used for a given sigma: 2 * ceil(3 sigma) + 1 (the kernel covers +-3 sigma,
// 3 taps at sigma 0.1 and 13 at sigma 2.0; torchvision's GaussianBlur takes the size explicitly,
// BYOL uses 23 at 224 px, whose taps beyond 3 sigma weigh under 0.3 %).
int blur_kernel_size(double sigma);
// Separable Gaussian blur (cv::getGaussianKernel weights), kernel side blur_kernel_size(sigma),
// reflected borders like torchvision's F.gaussian_blur (padding mode "reflect").
void gaussian_blur(cv::Mat& rgb, double sigma);
// Pixels >= threshold become 255 - pixel (ImageOps.solarize).
void solarize(cv::Mat& rgb, int threshold);

}  // namespace timclr::augment
