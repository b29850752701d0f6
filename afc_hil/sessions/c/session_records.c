/*
 * session_records.c - a batch of a session's row ticks as MCAP message records, in one native
 * call (afc_hil/sessions/native_records.py builds and loads it; docs/architecture.md, "MCAP
 * sessions").
 *
 * The writer process gets the run's ticks in batches: per tick its time t and one value tuple
 * per channel. orjson.dumps of such a batch is the text
 *
 *     [[t,[[v,v,...],[v,"s",...],...]],[t,[...]],...]
 *
 * and every message of the batch is made of that text's tokens: {"t":<t>,"<f>":<v>,...}. This
 * walks the text once and writes, tick after tick and channel after channel, each message's
 * MCAP record (opcode, record length, channel id, sequence, log time, publish time, then the
 * JSON) into one buffer, the same bytes the Python path writes (encoding.py's RowTemplate and
 * mcap_file.py's add_ticks). Nothing is computed: a number's digits are orjson's (the
 * shortest that round-trip, as repr's are); only where orjson lays them out otherwise than
 * float.__repr__ does (an exponent, or a fixed "0.0000..." below 1e-4) is the token written in
 * repr's layout, from the same digits (CPython's format_float_short, 'r' mode: an exponent
 * when the decimal point is at or left of the fourth place after it, or beyond sixteen
 * digits).
 *
 * Anything else (a null, which is a NaN, an inf or a None; a true or false; a string with an
 * escape or a non-ASCII byte, which json.dumps writes otherwise than orjson; a value of the
 * other kind than the channel's first row had; a tuple of another length) makes the call
 * return REFUSED without a word written that counts: the Python path then writes the batch.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

enum { REFUSED = -1, NO_ROOM = -2 };
enum { KIND_NUMBER = 0, KIND_STRING = 1 };
enum { OPCODE_MESSAGE = 0x05, HEAD_BYTES = 31, MAX_TOKEN = 64 };

typedef struct {
    const char *at;   /* the next byte to read */
    const char *end;  /* one past the text */
} Text;

typedef struct {
    char *at;         /* the next byte to write */
    char *end;        /* one past the buffer */
    int full;         /* 1 once a write found no room */
} Out;

static int expect(Text *text, char c) {
    if (text->at >= text->end || *text->at != c) return 0;
    text->at++;
    return 1;
}

static int put(Out *out, const char *bytes, size_t n) {
    if ((size_t)(out->end - out->at) < n) { out->full = 1; return 0; }
    memcpy(out->at, bytes, n);
    out->at += n;
    return 1;
}

static void put_le(char *at, uint64_t value, int bytes) {
    for (int i = 0; i < bytes; i++) at[i] = (char)((value >> (8 * i)) & 0xff);
}

static int is_digit(char c) { return c >= '0' && c <= '9'; }

/* The end of the JSON number token at text->at (digits, '-', '+', '.', 'e', 'E'); NULL if
 * the token there is not a number (null, true, false, a string, a bracket). *exponent is set
 * to 1 if the token has an exponent. */
static const char *number_end(const Text *text, int *exponent) {
    const char *p = text->at;
    *exponent = 0;
    if (p >= text->end || !(is_digit(*p) || *p == '-')) return NULL;
    for (; p < text->end; p++) {
        char c = *p;
        if (is_digit(c) || c == '.' || c == '-' || c == '+') continue;
        if (c == 'e' || c == 'E') { *exponent = 1; continue; }
        break;
    }
    return p;
}

/* 1 if float.__repr__ may lay the number [p, end) out otherwise than orjson did: it has an
 * exponent, or it is a fixed "0.0000..." (|x| < 1e-4, where repr writes an exponent). */
static int needs_repr_layout(const char *p, const char *end, int exponent) {
    if (exponent) return 1;
    if (*p == '-') p++;
    return end - p >= 6 && memcmp(p, "0.0000", 6) == 0;
}

/* The number [p, end) in float.__repr__'s layout (CPython's format_float_short, mode 'r'):
 * its digits d1 d2 ... dn with the value 0.d1d2...dn x 10^decpt, written with an exponent
 * (d1[.d2...dn]e[+-]XX, at least two exponent digits) when decpt <= -4 or decpt > 16, else in
 * fixed notation with at least one digit after the point. 0 if it is no number. */
static int put_repr_layout(Out *out, const char *p, const char *end) {
    char digits[MAX_TOKEN], text[2 * MAX_TOKEN];
    int n = 0, decpt = 0, seen_point = 0, negative = 0, exponent = 0, exponent_sign = 1, len = 0;
    if (p < end && *p == '-') { negative = 1; p++; }
    for (; p < end && (is_digit(*p) || *p == '.'); p++) {
        if (*p == '.') { if (seen_point) return 0; seen_point = 1; continue; }
        if (n == 0 && *p == '0') { if (seen_point) decpt--; continue; }  /* leading zeros */
        if (n >= MAX_TOKEN - 1) return 0;
        digits[n++] = *p;
        if (!seen_point) decpt++;
    }
    if (p < end) {
        if (*p != 'e' && *p != 'E') return 0;
        p++;
        if (p < end && (*p == '+' || *p == '-')) { exponent_sign = *p == '-' ? -1 : 1; p++; }
        if (p >= end) return 0;
        for (; p < end; p++) {
            if (!is_digit(*p) || exponent > 10000) return 0;
            exponent = 10 * exponent + (*p - '0');
        }
    }
    while (n > 0 && digits[n - 1] == '0') n--;  /* trailing zeros */
    if (negative) text[len++] = '-';
    if (n == 0) {  /* a zero */
        memcpy(text + len, "0.0", 3);
        return put(out, text, len + 3);
    }
    decpt += exponent_sign * exponent;
    if (decpt <= -4 || decpt > 16) {
        int e = decpt - 1, a = e < 0 ? -e : e;
        text[len++] = digits[0];
        if (n > 1) { text[len++] = '.'; memcpy(text + len, digits + 1, n - 1); len += n - 1; }
        text[len++] = 'e';
        text[len++] = e < 0 ? '-' : '+';
        char exp_digits[8];
        int m = 0;
        do { exp_digits[m++] = (char)('0' + a % 10); a /= 10; } while (a > 0);
        if (m < 2) exp_digits[m++] = '0';
        while (m > 0) text[len++] = exp_digits[--m];
    } else if (decpt <= 0) {
        text[len++] = '0'; text[len++] = '.';
        for (int i = 0; i < -decpt; i++) text[len++] = '0';
        memcpy(text + len, digits, n); len += n;
    } else if (decpt < n) {
        memcpy(text + len, digits, decpt); len += decpt;
        text[len++] = '.';
        memcpy(text + len, digits + decpt, n - decpt); len += n - decpt;
    } else {
        memcpy(text + len, digits, n); len += n;
        for (int i = n; i < decpt; i++) text[len++] = '0';
        text[len++] = '.'; text[len++] = '0';
    }
    return put(out, text, len);
}

/* The number token at text->at, written as float.__repr__ (or json.dumps, for an int) writes it. */
static int copy_number(Text *text, Out *out) {
    int exponent;
    const char *p = text->at, *end = number_end(text, &exponent);
    if (end == NULL || end - p >= MAX_TOKEN) return 0;
    text->at = end;
    return needs_repr_layout(p, end, exponent) ? put_repr_layout(out, p, end) : put(out, p, end - p);
}

/* The string token at text->at, copied as it is: only plain printable ASCII without an escape
 * (where json.dumps and orjson write the same bytes). */
static int copy_string(Text *text, Out *out) {
    const char *p = text->at;
    if (p >= text->end || *p != '"') return 0;
    for (p++; p < text->end && *p != '"'; p++)
        if (*p == '\\' || (unsigned char)*p < 0x20 || (unsigned char)*p >= 0x7f) return 0;
    if (p >= text->end) return 0;
    p++;
    int ok = put(out, text->at, p - text->at);
    text->at = p;
    return ok;
}

/* One channel's message of one tick: '{"t":' t, then each field's key and value, then '}'. */
static int put_message(Text *text, Out *out, const char *t, size_t t_len, const unsigned char *kinds,
                       size_t n_fields, const char *keys, const size_t *key_lengths) {
    if (!put(out, keys, key_lengths[0]) || !put(out, t, t_len) || !expect(text, '[')) return 0;
    keys += key_lengths[0];
    for (size_t f = 0; f < n_fields; f++) {
        if (f > 0 && !expect(text, ',')) return 0;
        if (!put(out, keys, key_lengths[f + 1])) return 0;
        keys += key_lengths[f + 1];
        if (!(kinds[f] == KIND_STRING ? copy_string(text, out) : copy_number(text, out))) return 0;
    }
    return expect(text, ']') && put(out, "}", 1);
}

/*
 * The records of a batch of n_ticks row ticks of n_channels channels.
 *
 * text, text_len    orjson.dumps(batch), batch = [(t, (row_0, ..., row_{n_channels-1})), ...]
 * n_fields          per channel, its number of fields (t not counted)
 * kinds             per channel, per field: KIND_NUMBER or KIND_STRING (its first row's)
 * keys, key_lengths per channel, n_fields + 1 pieces: '{"t":' then ',"<field>":' for each field
 * channel_ids       per channel, its MCAP channel id
 * log_times         per tick, round(t * 1e9): the log and the publish time of its messages
 * first_sequence    the first tick's sequence number (the next ticks count up)
 * out, capacity     where the records go
 * record_ends       per message (tick by tick, channels in order), the end of its record in out
 *
 * Returns the bytes written, REFUSED if the batch holds something the Python path must write,
 * NO_ROOM if capacity is too small.
 */
long afc_session_records(const char *text, size_t text_len, size_t n_ticks, size_t n_channels,
                         const size_t *n_fields, const unsigned char *kinds, const char *keys,
                         const size_t *key_lengths, const uint16_t *channel_ids, const uint64_t *log_times,
                         uint32_t first_sequence, char *out, size_t capacity, uint64_t *record_ends) {
    Text in = {text, text + text_len};
    Out o = {out, out + capacity, 0};
    if (!expect(&in, '[')) return REFUSED;
    for (size_t i = 0; i < n_ticks; i++) {
        char t[2 * MAX_TOKEN];
        Out t_out = {t, t + sizeof t, 0};
        if ((i > 0 && !expect(&in, ',')) || !expect(&in, '[') || !copy_number(&in, &t_out)) return REFUSED;
        if (!expect(&in, ',') || !expect(&in, '[')) return REFUSED;
        const unsigned char *channel_kinds = kinds;
        const char *channel_keys = keys;
        const size_t *channel_key_lengths = key_lengths;
        for (size_t c = 0; c < n_channels; c++) {
            if (c > 0 && !expect(&in, ',')) return REFUSED;
            if ((size_t)(o.end - o.at) < HEAD_BYTES) return NO_ROOM;
            char *head = o.at;
            o.at += HEAD_BYTES;
            if (!put_message(&in, &o, t, (size_t)(t_out.at - t), channel_kinds, n_fields[c], channel_keys,
                             channel_key_lengths))
                return o.full ? NO_ROOM : REFUSED;
            uint64_t data_bytes = (uint64_t)(o.at - head - HEAD_BYTES);
            head[0] = OPCODE_MESSAGE;
            put_le(head + 1, 22 + data_bytes, 8);
            put_le(head + 9, channel_ids[c], 2);
            put_le(head + 11, first_sequence + (uint32_t)i, 4);
            put_le(head + 15, log_times[i], 8);
            put_le(head + 23, log_times[i], 8);
            record_ends[i * n_channels + c] = (uint64_t)(o.at - out);
            for (size_t f = 0; f <= n_fields[c]; f++) channel_keys += channel_key_lengths[f];
            channel_key_lengths += n_fields[c] + 1;
            channel_kinds += n_fields[c];
        }
        if (!expect(&in, ']') || !expect(&in, ']')) return REFUSED;
    }
    if (!expect(&in, ']') || in.at != in.end) return REFUSED;
    return (long)(o.at - out);
}
