"""mutate.py: the edits both fuzzers make (imported by files.py and
http.py): byte changes, hostile tokens inserted, spans cut or repeated,
a tail cut off. Deterministic for a given random.Random."""


def mutate(rng, data, tokens, edits=(1, 6)):
    b = bytearray(data)
    for _ in range(rng.randint(*edits)):
        op, i = rng.random(), rng.randrange(len(b) + 1)
        if op < 0.3 and b:
            b[rng.randrange(len(b))] = rng.randrange(256)
        elif op < 0.6:
            b[i:i] = rng.choice(tokens)
        elif op < 0.75:
            del b[i:i + rng.randint(1, 40)]
        elif op < 0.85:
            b[i:i] = b[i:i + rng.randint(1, 200)] * rng.randint(1, 3)
        else:
            b = b[:i]
    return bytes(b)
