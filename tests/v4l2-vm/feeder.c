/* Feeds a v4l2loopback output node from a file of frames, one frame per period, so the
 * loopback capture node behaves like a camera at a fixed rate. Built static on the host
 * (the guest runs it under emulation, where ffmpeg needs seconds just to start).
 *
 *   feeder DEVICE YUYV|MJPG WIDTH HEIGHT FPS FILE [LOOPS [HOLD]]
 *
 * YUYV files are WIDTH*HEIGHT*2-byte frames back to back; MJPG files are JPEGs back to back
 * (ffmpeg -f mjpeg), split at each end-of-image marker: JPEG byte stuffing keeps FF D9 out of
 * the entropy-coded data. LOOPS 0 (the default) repeats forever. Prints "feeding" once the
 * first frame is written.
 *
 * HOLD 1: a known clip through the real path. The first frame is written again and again
 * (a still scene) until SIGUSR1, so the reader can start at leisure; then the clip plays
 * from its first frame and the feeder prints "clip from sequence K": v4l2loopback numbers
 * buffers by writes since the writer opened, so capture sequence K + i is clip frame i. */
#define _GNU_SOURCE
#include <errno.h>
#include <signal.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static void die(const char *what) {
    fprintf(stderr, "feeder: %s: %s\n", what, strerror(errno));
    exit(1);
}

struct frame { const unsigned char *data; size_t len; };

static volatile sig_atomic_t go;
static void on_usr1(int sig) { (void)sig; go = 1; }

static void wait_period(struct timespec *next, long period_ns) {
    next->tv_nsec += period_ns;
    while (next->tv_nsec >= 1000000000L) {
        next->tv_nsec -= 1000000000L;
        next->tv_sec++;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, next, NULL) == EINTR) {
    }
}

static size_t split(const unsigned char *d, size_t n, int mjpg, size_t fsize, struct frame **out) {
    size_t cap = 64, count = 0;
    struct frame *f = malloc(cap * sizeof *f);
    size_t i = 0;
    while (i < n) {
        size_t len;
        if (mjpg) {
            size_t j = i + 2;
            while (j + 1 < n && !(d[j] == 0xFF && d[j + 1] == 0xD9)) j++;
            if (j + 1 >= n) break;
            len = j + 2 - i;
        } else {
            if (i + fsize > n) break;
            len = fsize;
        }
        if (count == cap) f = realloc(f, (cap *= 2) * sizeof *f);
        f[count].data = d + i;
        f[count].len = len;
        count++;
        i += len;
    }
    *out = f;
    return count;
}

int main(int argc, char **argv) {
    if (argc < 7) {
        fprintf(stderr, "usage: feeder DEVICE YUYV|MJPG WIDTH HEIGHT FPS FILE [LOOPS]\n");
        return 2;
    }
    int mjpg = strcmp(argv[2], "MJPG") == 0;
    unsigned w = atoi(argv[3]), h = atoi(argv[4]), fps = atoi(argv[5]);
    long loops = argc > 7 ? atol(argv[7]) : 0;
    int hold = argc > 8 && atoi(argv[8]) == 1;
    if (hold) {
        struct sigaction sa = {.sa_handler = on_usr1};
        sigemptyset(&sa.sa_mask);
        if (sigaction(SIGUSR1, &sa, NULL) < 0) die("sigaction");
    }

    int in = open(argv[6], O_RDONLY);
    if (in < 0) die(argv[6]);
    struct stat st;
    if (fstat(in, &st) < 0) die("fstat");
    /* Read it all up front: the file lives on the host (9p), and paging it in frame by
     * frame under emulation cannot keep a 640x480 YUYV stream at 30 fps. */
    unsigned char *data = malloc(st.st_size);
    if (!data) die("malloc");
    for (off_t got = 0; got < st.st_size;) {
        ssize_t r = read(in, data + got, st.st_size - got);
        if (r <= 0) die("read");
        got += r;
    }
    struct frame *frames;
    size_t n = split(data, st.st_size, mjpg, (size_t)w * h * 2, &frames);
    if (n == 0) {
        fprintf(stderr, "feeder: no frames in %s\n", argv[6]);
        return 1;
    }

    int fd = open(argv[1], O_RDWR);
    if (fd < 0) die(argv[1]);
    struct v4l2_format fmt = {.type = V4L2_BUF_TYPE_VIDEO_OUTPUT};
    fmt.fmt.pix.width = w;
    fmt.fmt.pix.height = h;
    fmt.fmt.pix.pixelformat = mjpg ? V4L2_PIX_FMT_MJPEG : V4L2_PIX_FMT_YUYV;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    fmt.fmt.pix.bytesperline = mjpg ? 0 : w * 2;
    fmt.fmt.pix.sizeimage = w * h * 2; /* a JPEG frame is far smaller than raw 4:2:2 */
    fmt.fmt.pix.colorspace = V4L2_COLORSPACE_SRGB;
    if (ioctl(fd, VIDIOC_S_FMT, &fmt) < 0) die("VIDIOC_S_FMT");
    struct v4l2_streamparm parm = {.type = V4L2_BUF_TYPE_VIDEO_OUTPUT};
    parm.parm.output.timeperframe.numerator = 1;
    parm.parm.output.timeperframe.denominator = fps;
    if (ioctl(fd, VIDIOC_S_PARM, &parm) < 0) die("VIDIOC_S_PARM");

    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    long period_ns = 1000000000L / fps;
    long written = 0;
    if (hold) {
        printf("feeding %zu frames of %s %ux%u at %u fps, holding the first\n", n, argv[2], w, h,
               fps);
        fflush(stdout);
        while (!go) {
            if (write(fd, frames[0].data, frames[0].len) < 0) die("write");
            written++;
            wait_period(&next, period_ns);
        }
        printf("clip from sequence %ld\n", written);
        fflush(stdout);
    }
    for (long loop = 0; loops == 0 || loop < loops; loop++) {
        for (size_t i = 0; i < n; i++) {
            if (write(fd, frames[i].data, frames[i].len) < 0) die("write");
            written++;
            if (!hold && loop == 0 && i == 0) {
                printf("feeding %zu frames of %s %ux%u at %u fps\n", n, argv[2], w, h, fps);
                fflush(stdout);
            }
            wait_period(&next, period_ns);
        }
    }
    return 0;
}
