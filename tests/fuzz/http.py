#!/usr/bin/env python3
"""http.py URL SEED COUNT: a seeded fuzz of the daemon's HTTP surface.
COUNT requests with mutated bodies (point sets, options), paths, methods,
media types, Content-Length values and chunked bodies. Each must get a
status line; a 4xx must be application/problem+json; no 5xx but 503 (a
full queue). After the last, /healthz must still answer 200. HTTP that
libmicrohttpd itself refuses before the daemon sees it (a negative or
non-numeric Content-Length) is not sent: its reply is the library's.
Prints "fuzz_http: N passed, N failed"."""
import random
import socket
import sys
import urllib.parse

from mutate import mutate

BODIES = [
    b'{"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1],[0.3,0.3,0.3]]}',
    b'{"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1],[0.3,0.3,0.3]], "options": '
    b'{"max_impact": 0.2, "target_dihedral": 10, "time_limit": 1, "seed": 3, '
    b'"peel": true}}',
    b'{"periodic": true, "points": [[0.1,0.1,0.1],[0.6,0.1,0.1],[0.1,0.6,0.1],'
    b'[0.1,0.1,0.6],[0.6,0.6,0.6]], "options": {"time_limit": 1}}',
]
TOKENS = [b'1e309', b'NaN', b'-1', b'[', b']', b'{', b'}', b',', b'"',
          b'\\u0000', b'null', b'"options":{"max_impact":0.7},',
          b'"options":[],', b'"options":{"seed":-1},',
          b'"options":{"time_limit":1e308},', b'"options":{"threads":99999},',
          b'"options":{"bogus":1},', b'\x00', b'9' * 300, b'"periodic":true,',
          b'"box":[-1,1,1],']
PATHS = ['/v1/jobs', '/v1/jobs?wait=1', '/v1/jobs?wait=-1', '/v1/jobs?wait=1e309',
         '/v1/jobs/../../etc/passwd', '/v1/jobs/%00', '/v1/jobs/zzz/result?format=vtu',
         '/v1/jobs/zzz/report.svg', '/v1/jobs?page=-1', '/v1/jobs?limit=99999999999',
         '/healthz', '/readyz', '/metrics', '/v1/jobs/' + 'a' * 5000,
         '/v1/openapi.yaml', '//v1//jobs', '/v1/jobs?format=%ff%fe']
METHODS = ['POST', 'POST', 'POST', 'GET', 'DELETE', 'PUT', 'PATCH', 'HEAD',
           'OPTIONS', 'BREW']
TYPES = [b'application/json', b'application/x-www-form-urlencoded',
         b'text/plain', None, b'application/json; charset=utf-8']


def request(rng):
    body = mutate(rng, rng.choice(BODIES), TOKENS, (0, 5))
    method, path = rng.choice(METHODS), rng.choice(PATHS)
    head = [b'%s %s HTTP/1.1' % (method.encode(), path.encode()), b'Host: x',
            b'Connection: close']
    t = rng.choice(TYPES)
    if t:
        head.append(b'Content-Type: ' + t)
    k = rng.random()
    if k < 0.8:
        head.append(b'Content-Length: %d' % len(body))
    elif k < 0.9:
        # a wrong length: shorter than the body, or far over --max-body,
        # which a POST must refuse from the header alone. Any other length
        # longer than the body is an incomplete request, which gets no
        # answer when the client stops sending (the connection closes).
        head.append(b'Content-Length: %d' % rng.choice(
            [0, min(1, len(body))] + ([10 ** 12] if method == 'POST' else [])))
    else:
        head.append(b'Transfer-Encoding: chunked')
        body = b'%x\r\n%s\r\n0\r\n\r\n' % (len(body), body)
    if rng.random() < 0.1:
        head.append(b'Prefer: wait=' + rng.choice([b'1', b'-3', b'abc', b'1e999']))
    return method, path, b'\r\n'.join(head) + b'\r\n\r\n' + body


def send(host, port, raw):
    s = socket.create_connection((host, port), timeout=60)
    try:
        s.sendall(raw)
        s.shutdown(socket.SHUT_WR)
    except OSError:
        pass   # the daemon may answer and close before the body is sent
    data = b''
    try:
        while True:
            c = s.recv(65536)
            if not c:
                break
            data += c
    except (socket.timeout, ConnectionResetError):
        pass
    s.close()
    return data


def judge(method, resp):
    line = resp.split(b'\r\n', 1)[0]
    if not line.startswith(b'HTTP/1.1 '):
        return 'no status line'
    code = int(line[9:12])
    head = resp.split(b'\r\n\r\n', 1)[0].lower()
    if 400 <= code < 500 and method != 'HEAD' and \
            b'content-type: application/problem+json' not in head:
        return '%d without application/problem+json' % code
    if code >= 500 and code != 503:
        return 'status %d' % code
    return None


def main(argv):
    url, seed, count = urllib.parse.urlparse(argv[1]), int(argv[2]), int(argv[3])
    rng, passed, failed = random.Random(seed), 0, 0
    for k in range(count):
        method, path, raw = request(rng)
        why = judge(method, send(url.hostname, url.port, raw))
        if why is None:
            passed += 1
        else:
            failed += 1
            print('FAIL request %d (seed %d): %s %s: %s' % (k, seed, method, path[:80], why))
    health = send(url.hostname, url.port,
                  b'GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n')
    if health.startswith(b'HTTP/1.1 200'):
        passed += 1
    else:
        failed += 1
        print('FAIL /healthz after the fuzz: %r' % health[:100])
    print('fuzz_http: %d passed, %d failed' % (passed, failed))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
