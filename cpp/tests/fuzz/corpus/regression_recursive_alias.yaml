a: &a [x, x, x, x, x, x, x, x, x, x]
b: &b [ÿÿÿÿ *b, *b, *b, *b, *b]
d: c, *c, *c, *c, *c, *c]
