/* svg.c: see svg.h. Coordinates are computed in user units of a fixed
 * 900-wide canvas; numbers print with %.1f, which keeps the file small
 * and is far below a pixel. */
#include "svg.h"

#include <math.h>
#include <stdio.h>

#define W 900.0
#define PANEL_H 280.0
#define TOP 80.0
#define ML 80.0    /* left margin of a plot area */
#define MR 30.0
#define PT 40.0    /* panel top to plot top */
#define PB 50.0    /* plot bottom to panel bottom */

#define C_BEFORE "#1f77b4"
#define C_AFTER "#ff7f0e"

double dls_svg_tick_step(double range, int n)
{
    if (!(range > 0) || n < 1)
        return 1;
    double raw = range / n;
    double p = pow(10, floor(log10(raw)));
    double f = raw / p;
    double nice = f <= 1 ? 1 : (f <= 2 ? 2 : (f <= 5 ? 5 : 10));
    return nice * p;
}

static int64_t max_count(const dls_hist *h)
{
    int64_t m = 0;
    for (int i = 0; i < h->n; i++) {
        if (h->before && h->before[i] > m)
            m = h->before[i];
        if (h->after && h->after[i] > m)
            m = h->after[i];
    }
    return m;
}

static void axes(dls_buf *b, const dls_hist *h, double y0, double ymax)
{
    double x0 = ML, x1 = W - MR, top = y0 + PT, bot = y0 + PANEL_H - PB;
    double xlo = h->lo, xhi = h->lo + h->width * h->n;
    dls_buf_printf(b, "<g class=\"axes\" stroke=\"#333\" fill=\"none\">"
                   "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>"
                   "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>"
                   "</g>\n", x0, bot, x1, bot, x0, bot, x0, top);
    double step = dls_svg_tick_step(xhi - xlo, 9);
    for (double v = ceil(xlo / step) * step; v <= xhi + 1e-9; v += step) {
        double x = x0 + (v - xlo) / (xhi - xlo) * (x1 - x0);
        dls_buf_printf(b, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" "
                       "y2=\"%.1f\" stroke=\"#333\"/><text x=\"%.1f\" "
                       "y=\"%.1f\" text-anchor=\"middle\">%g</text>\n", x,
                       bot, x, bot + 5, x, bot + 18, v);
    }
    double ys = dls_svg_tick_step(ymax, 4);
    for (double v = 0; v <= ymax + 1e-9; v += ys) {
        double y = bot - v / ymax * (bot - top);
        dls_buf_printf(b, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" "
                       "y2=\"%.1f\" stroke=\"#ddd\"/><text x=\"%.1f\" "
                       "y=\"%.1f\" text-anchor=\"end\">%g</text>\n", x0, y,
                       x1, y, x0 - 6, y + 4, v);
    }
    dls_buf_printf(b, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">",
                   (x0 + x1) / 2, bot + 38);
    dls_buf_xml(b, h->xlabel);
    dls_buf_printf(b, "</text>\n<text transform=\"translate(%.1f,%.1f) "
                   "rotate(-90)\" text-anchor=\"middle\">tetrahedra</text>\n",
                   x0 - 55, (top + bot) / 2);
}

static void bars(dls_buf *b, const dls_hist *h, const int64_t *c,
                 const char *color, const char *cls, double y0, double ymax)
{
    if (c == NULL)
        return;
    double x0 = ML, x1 = W - MR, top = y0 + PT, bot = y0 + PANEL_H - PB;
    double bw = (x1 - x0) / h->n;
    dls_buf_printf(b, "<g class=\"%s\" fill=\"%s\" fill-opacity=\"0.55\" "
                   "stroke=\"%s\" stroke-width=\"0.5\">\n", cls, color,
                   color);
    for (int i = 0; i < h->n; i++) {
        if (c[i] <= 0)
            continue;
        double hgt = (double)c[i] / ymax * (bot - top);
        if (hgt < 1)
            hgt = 1;   /* one sliver must stay visible */
        dls_buf_printf(b, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" "
                       "height=\"%.1f\"><title>%g to %g: %lld</title></rect>"
                       "\n", x0 + i * bw, bot - hgt, bw, hgt,
                       h->lo + i * h->width, h->lo + (i + 1) * h->width,
                       (long long)c[i]);
    }
    dls_buf_puts(b, "</g>\n");
}

static void legend(dls_buf *b, double y0)
{
    double x = W - MR - 190, y = y0 + PT + 6;
    dls_buf_printf(b, "<g class=\"legend\"><rect x=\"%.1f\" y=\"%.1f\" "
                   "width=\"14\" height=\"14\" fill=\"" C_BEFORE "\" "
                   "fill-opacity=\"0.55\"/><text x=\"%.1f\" y=\"%.1f\">before"
                   " (original points)</text>", x, y, x + 20, y + 12);
    dls_buf_printf(b, "<rect x=\"%.1f\" y=\"%.1f\" width=\"14\" "
                   "height=\"14\" fill=\"" C_AFTER "\" fill-opacity=\"0.55\""
                   "/><text x=\"%.1f\" y=\"%.1f\">after (moved points)</text>"
                   "</g>\n", x, y + 20, x + 20, y + 32);
}

static void panel(dls_buf *b, const dls_hist *h, double y0)
{
    dls_buf_printf(b, "<g class=\"panel\">\n<text x=\"%.1f\" y=\"%.1f\" "
                   "font-weight=\"bold\">", ML, y0 + 24);
    dls_buf_xml(b, h->title);
    dls_buf_puts(b, "</text>\n");
    if (h->n <= 0 || !(h->width > 0)) {
        dls_buf_printf(b, "<text x=\"%.1f\" y=\"%.1f\">no data</text>\n"
                       "</g>\n", ML, y0 + PANEL_H / 2);
        return;
    }
    int64_t m = max_count(h);
    double ymax = m > 0 ? (double)m : 1;
    double ys = dls_svg_tick_step(ymax, 4);
    ymax = ceil(ymax / ys) * ys;
    axes(b, h, y0, ymax);
    bars(b, h, h->before, C_BEFORE, "before", y0, ymax);
    bars(b, h, h->after, C_AFTER, "after", y0, ymax);
    legend(b, y0);
    dls_buf_puts(b, "</g>\n");
}

void dls_svg_report(dls_buf *out, const char *title, const char *subtitle,
                    const dls_hist *h, int nh)
{
    double height = TOP + nh * PANEL_H + 10;
    dls_buf_printf(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                   "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\""
                   " width=\"%.0f\" height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\""
                   " font-family=\"sans-serif\" font-size=\"12\">\n"
                   "<title>", W, height, W, height);
    dls_buf_xml(out, title);
    dls_buf_printf(out, "</title>\n<rect width=\"%.0f\" height=\"%.0f\" "
                   "fill=\"white\"/>\n<text x=\"%.1f\" y=\"30\" "
                   "font-size=\"18\" font-weight=\"bold\">", W, height, ML);
    dls_buf_xml(out, title);
    dls_buf_printf(out, "</text>\n<text x=\"%.1f\" y=\"54\" fill=\"#555\">",
                   ML);
    dls_buf_xml(out, subtitle);
    dls_buf_puts(out, "</text>\n");
    for (int i = 0; i < nh; i++)
        panel(out, &h[i], TOP + i * PANEL_H);
    dls_buf_puts(out, "</svg>\n");
}
