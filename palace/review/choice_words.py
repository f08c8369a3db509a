"""Which option a choice answer in the learner's own words names.

A learner who answers a choice prompt with a sentence ('greedy: argmax of the online
network', 'reproducibility', '4x the learning rate') names an option when the words that set
that option apart are in the answer. Words are compared by their Snowball stems
('reproducibility' and 'reproduced' are 'reproduc'), a few synonyms ('net' and 'network',
'argmax' and 'largest', 'immediate' and 'next'), and numbers by value ('1M' is 'a million',
'4x' is 'multiply … 4'), a CamelCase name by its words ('BinaryReplayBuffer' has 'binary'),
'can't' and 'cannot' as negations, and 'cut off', 'avoid', 'prevent' as ones ('to cut off the
future term' is 'no future term').

Each word of the answer weighs by how few options have it: a word only one option has weighs 1,
a word every option has weighs nothing; a word no option has (the learner's own elaboration:
'agent' and 'earns' in 'the reward the agent earns') is no evidence either way. The option
named is the one the answer's words weigh most for, by a clear margin, covering at least half
of the answer's words that some option uses, with at least one word no other option has or
two that only it has together (a weaker best will do where no other option has any evidence).
An identifier is its words ('target sync interval' for target_update_interval). Negation: the words a negation
rules out ('no squashing', 'not the target') are no evidence for any option, and an option
that asserts a word the answer rules out (or rules out a word the answer asserts) is never
the one named. A negation word alone names nothing, nor does a bare two-word contrast ('past
vs future': which is which?). When nothing clearly wins the caller asks
again.

British and American spellings are one word ('generalises', 'generalizes'); 'X is not
supported' (or allowed, possible) rules X out as 'can't X' does; an answer that denies a
difference ('no difference', 'they're the same' alone) is 'there is none'. Words are a bag, so
one more check keeps their pairing: an answer whose clauses pair the words of two of the
option's clauses the other way round ('an EWMA looks forward, the discount backward' for 'an
EWMA weighs past values; γ weighs future rewards') names no option, and is wrong (`crossed`).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import snowballstemmer

from palace.review.answers import clean
from palace.review.numbers import read_number

_STEMMER = snowballstemmer.stemmer("english")

_STOP = frozenset("""a an the of to in on at by for from with and or as is are was were be been
being it its it's this that these those there here they them their we you i he she his her do
does did doing so then than which who whom what when where how just also very each into onto
upon about would will can could should may might must has have had any some s t get gets got
getting gotten become becomes became becoming""".split())
_NEGATIONS = frozenset({"not", "no", "never", "without", "nor", "neither", "nobody", "noone"})
# 'does nothing', 'computes nothing': the thing said is that nothing happens, so these assert
# 'not' and a word of their own, and rule out none of the words after them.
_NOTHING = frozenset({"nothing", "none"})
_SOMETHING = frozenset({"someth", "all"})  # stems: something, everything
_SCOPE_ENDS = frozenset({"but", "so", "because", "since", "while", "whereas", "yet", "and",
                         "only"})
_SCOPE_WORDS = 6  # a negation rules out at most this many content words after it

# Synonyms, by Snowball stem: each maps to the first of its group.
_SYNONYMS = {stem: group[0] for group in (
    ("max", "largest", "biggest", "highest", "maximum", "greatest", "best", "argmax", "top"),
    ("min", "smallest", "lowest", "minimum", "least", "argmin"),
    ("network", "net"),
    ("next", "immedi"),
    ("error", "except", "rais", "fail", "crash", "throw"),
    ("repeat", "reproduc"),
    ("multipli", "x"),
    ("divid", "split"),
    ("inplac",),
    # a small domain lexicon: the words people use for the same idea in this palace
    ("move", "motion", "movement", "direct", "veloc", "speed", "fast"),
    ("accumul", "add", "sum", "onto", "pile"),
    ("bound", "clip", "cap", "limit"),
    ("noth", "noop"),
    ("huge", "big", "larg", "outlier"),
    ("stabl", "stabil", "steadi"),
    ("reward", "point"),
    ("mean", "averag"),
    ("root", "sqrt"),
    ("final", "last"),
    ("onli", "mere", "sole"),
    ("past", "backward", "previous", "earlier"),
    ("futur", "forward", "ahead", "later"),
    ("gamma", "discount"),
    ("all", "everyth"),
    ("plot", "visualis", "visual", "display"),
    ("one", "singl"),
    ("accept", "take"),
    ("same", "ident"),
) for stem in group}
# Phrases of the same lexicon that are not one word each ('moving average' is no motion).
_PHRASES = ((re.compile(r"\bmoving\s+average"), "running average"),
            (re.compile(r"\b(?:way\s+|far\s+)?too\s+many\b"), " huge "),
            (re.compile(r"\bforward\s+pass(?:es)?\b"), " network "),  # no 'forward' in time
            # the usual word for an agent that values only the next reward
            (re.compile(r"\bshort[\s-]*sighted\b|\bmyopic\b"), " only next "),
            # 'just the next reward' is 'only'; 'just before' is 'right before'
            (re.compile(r"\bjust\b(?!\s+(?:before|after|as|like|when|under|over|below|above)\b)"),
             " only "),
            # an answer that denies the difference asked for says there is none
            (re.compile(r"\b(?:no|not\s+any|nothing)\s+(?:real\s+)?differen\w*|"
                        r"\bnot\s+(?:any\s+)?different\b"), " nothing "),
            (re.compile(r"\bwhich\s+way\b"), " direction "),
            # 'where the ball is heading' is where it is going
            (re.compile(r"(?:\bis|\bare|\bwas|'s)\s+head(?:ing|ed)\b"), " is going "),
            (re.compile(r"\bback[\s-]*prop\w*"), " loss flows back "),
            (re.compile(r"\b(?:de|un)correlat\w*"), " break correlation "),
            (re.compile(r"\b(?:run|running|ran|go|going|went)\s+(?:round\s+)?after\b"),
             " chase "),
            # words that say a thing is taken away: 'cut off the future term' is 'no future term'
            # (not 'drop' or 'ignore': options say 'Drop it: …' as the action itself)
            (re.compile(r"\b(?:cut|cuts|cutting)\s+off\b|\bzero(?:e?s|ed|ing)?\s+out\b|"
                        r"\b(?:avoid|prevent)\w*|\blest\b"), " no "),
            (re.compile(r"\bo\s*\(\s*n\s*\)"), " linear time "),
            (re.compile(r"\bquadrupl\w*"), " multiply 4 "),  # 'quadruple it': by 4
            # a convolution without strides steps one pixel: stride 1 (the card's own words)
            (re.compile(r"\b(?:no|without)\s+strid(?:es?|ing)\b|\bunstrided\b"), " stride 1 "),
            (re.compile(r"\b(?:g|gradients?)\s*(?:²|\^\s*2|\*\*\s*2)"), " squared gradient "))
_GREEK = {"ε": " epsilon ", "γ": " gamma ", "θ": " theta ", "δ": " delta ", "α": " alpha "}
_CONTRACTIONS = ((re.compile(r"\bcan't\b|\bcannot\b"), "can not"),
                 (re.compile(r"\bwon't\b"), "will not"), (re.compile(r"n't\b"), " not"))
_TOKEN = re.compile(r"(?P<times>\d+(?:\.\d+)?\s*(?:x|×|times)\b)|"
                    r"(?P<number>\d[\d,]*(?:\.\d+)?(?:\s*[km]\b)?)|"
                    r"(?P<word>[^\W\d]+)|(?P<break>[,;:.()!?])")
_SCALE_WORDS = {"million": 1e6, "thousand": 1e3, "billion": 1e9, "zero": 0, "zeros": 0,
                "zeroes": 0, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
                "eight": 8, "nine": 9, "ten": 10}  # 'one' is as often a pronoun
_PURPOSE = re.compile(r"^\W*(?:so\b|to\b|in\s+order\b|lest\b|otherwise\b|or\s+else\b)",
                      re.IGNORECASE)
_COUNTERFACTUAL = re.compile(r"\b(?:would|could)\b")
_BARE_CONTRAST = re.compile(r"^\W*\w+\W+(?:vs\.?|versus|or|and)\W+\w+\W*$", re.IGNORECASE)


# British and American spellings are one word ('generalises' is 'generalizes', 'behaviour'
# 'behavior'): Snowball strips -ize but not -ise. Both sides get the same change, so a word it
# over-reaches ('exercise') is still the same word on both.
_ISE = re.compile(r"(?<=[a-z]{3})(?:is|ys)(?=e|es|ed|ing|er|ers|ation|ations\b)")
_OUR = re.compile(r"(?<=[a-z]{3})our(?=s?\b|ed\b|ing\b|able\b)")


def _american(text: str) -> str:
    text = _ISE.sub(lambda m: m.group(0)[0] + "z", text)
    return _OUR.sub("or", text)


# 'subtraction with a bool tensor is not supported' says what 'you can't subtract a bool
# tensor' says: the negation is of the clause before it, so it goes in front of that clause.
_NOT_SUPPORTED = re.compile(r"(?:(?<=[,;:.(])|^)([^,;:.()]*?)\s+(?:is|are)\s+(?:not|never)\s+"
                            r"(?:supported|allowed|permitted|possible|valid)\b([^,;:.()]*)")
_SAME_ALONE = re.compile(r"^\W*(?:(?:they|the\s+two|both)\s*(?:'re|are)\s+)?(?:just\s+)?"
                         r"(?:(?:the\s+)?same|identical|equivalent|equal)(?:\s+thing)?\W*$")


@dataclass(frozen=True)
class Words:
    positive: frozenset[str]  # asserted, negation words as the one token 'not'
    negated: frozenset[str]  # ruled out ('no squashing': squash)
    # what each negation denies itself: the first two words it rules out, in order, before a
    # 'to' ('cannot scale to huge state spaces' denies the scaling, not that state spaces are
    # huge; 'does not depend on the policy' the depending)
    denied: tuple[tuple[str, ...], ...] = ()

    @property
    def all(self) -> frozenset[str]:
        return self.positive | self.negated


def _number(text: str) -> str | None:
    number = read_number(text.replace(" ", ""))
    return None if number is None else f"#{number.value:g}"


@cache
def words(text: str) -> Words:
    """The answer's (or an option's) words as stems, asserted or ruled out."""
    # 'BinaryReplayBuffer' is 'binary replay buffer', 'RuntimeError' a 'runtime error'
    text = re.sub(r"(?<=[a-z])(?=[A-Z][a-z])", " ", clean(text))
    text = text.casefold().replace("’", "'").replace("′", "'")
    text = re.sub(r"(?<=[a-z0-9])_(?=[a-z])", " ", text)  # target_update_interval: its words
    for pattern, replacement in _CONTRACTIONS:
        text = pattern.sub(replacement, text)
    for letter, name in _GREEK.items():
        text = text.replace(letter, name)
    text = re.sub(r"\bin[\s-]+place\b", "inplace", text)
    text = re.sub(r"\bno\s+one\b", "nobody", text)
    text = _american(text)
    text = _NOT_SUPPORTED.sub(r"not \1 \2", text)
    if _SAME_ALONE.match(text):
        text = " nothing "  # 'they're the same', said alone: no difference
    for pattern, replacement in _PHRASES:
        text = pattern.sub(replacement, text)
    text = re.sub(r"\b(?:rather\s+than|instead\s+of)\b", " not ", text)
    positive: set[str] = set()
    negated: set[str] = set()
    scope = 0
    ruled_out = 0  # words the current negation has ruled out so far
    denied: list[list[str]] = []
    heads = 0  # words of the current negation that it denies itself (`Words.denied`)
    for m in _TOKEN.finditer(text):
        if m.group("break"):
            # 'not (terminated or truncated)': an opening bracket right after it keeps the scope
            if m.group("break") != "(" or ruled_out:
                scope = 0
            continue
        found: list[str] = []
        if m.group("times"):
            count = re.match(r"\d+(?:\.\d+)?", m.group("times"))
            found = [f"#{float(count.group(0)):g}", "multipli"] if count else []
        elif m.group("number"):
            found = [n] if (n := _number(m.group("number"))) else []
        else:
            word = m.group("word")
            if word in _NEGATIONS:
                positive.add("not")
                scope, ruled_out, heads = _SCOPE_WORDS, 0, 2
                denied.append([])
                continue
            if word in ("to", "into", "onto", "such"):
                heads = 0
            if word in _NOTHING:
                positive.update(("not", "noth"))
                # 'nothing useful lost' rules out what it qualifies, as 'no useful …' does
                after = re.match(r"\s+([^\W\d]+)", text[m.end():])
                if after and after.group(1) not in _STOP | _NEGATIONS | _SCOPE_ENDS:
                    scope, ruled_out, heads = _SCOPE_WORDS, 0, 2
                    denied.append([])
                continue
            if word in _SCOPE_ENDS and ruled_out:
                scope = 0  # 'not random but greedy'; 'not because …' still negates what follows
            if word in _SCALE_WORDS:
                found = [f"#{_SCALE_WORDS[word]:g}"]
            elif word not in _STOP:
                stem = _STEMMER.stemWord(word)
                found = [_SYNONYMS.get(stem, stem)]
        for token in found:
            if scope > 0:
                negated.add(token)
                if heads > 0 and denied:
                    denied[-1].append(token)
                    heads -= 1
                scope -= 1
                ruled_out += 1
            else:
                positive.add(token)
    return Words(frozenset(positive), frozenset(negated - positive),
                 tuple(tuple(t for t in heads if t not in positive) for heads in denied))


_CLAUSE = re.compile(r"[;.]|,\s*(?:but|while|whereas|and)\b|\b(?:whereas|while)\b")


def _asserted_of_others(typed: str, option: str) -> frozenset[str]:
    """The words the option asserts only in clauses without the answer's subject (the words
    before the answer's first negation), where a clause with that subject negates too."""
    head = re.split(r"\b(?:not|no|never|cannot|can't|can not|\w+n't)\b", clean(typed).casefold(),
                    maxsplit=1)
    subject = words(head[0]).positive - {"not"} if len(head) == 2 else frozenset()
    if not subject:
        return frozenset()
    clauses = [words(part) for part in _CLAUSE.split(option) if part and part.strip()]
    own = [c for c in clauses if subject & c.all]
    if not own:  # (what the option says of the subject is subtracted below: no contrast)
        return frozenset()
    theirs = frozenset().union(*(c.positive for c in clauses if not subject & c.all))
    return theirs - frozenset().union(*(c.positive for c in own))


def _against(typed: str, option_text: str) -> tuple[frozenset[str], frozenset[str]]:
    """The words on which the answer and the option disagree (one asserts what the other rules
    out), and the words that look like a disagreement but are the same idea said another way
    (counted as agreement)."""
    answer, option = words(typed), words(option_text)
    against = (answer.negated & option.positive) | (answer.positive & option.negated)
    agreed: frozenset[str] = frozenset()
    if answer.negated & option.negated:
        # the same negation, its scope read wider in one of them ('one frame does not show
        # where the ball is going' and 'shows where the ball is, not where it is going')
        against -= answer.negated & option.positive
    if answer.negated and option.negated:
        # both deny, a word on either side of the negation: 'argmax can't run with gradients
        # on' and 'cannot compute argmax while gradients are on' say the same thing
        against -= answer.positive & option.negated
    # a number is the quantity a claim is about, not the claim: 'not bounded to [0, 1]' and
    # 'can be negative or above 1' disagree on no word
    against = {t for t in against if not t.startswith("#")}
    if against & answer.negated:
        # 'a table can't generalise between similar screens' and 'a table cannot scale …;
        # a network generalises between similar states': what the answer denies of its
        # subject, the option asserts only of another one: the same idea, not a conflict
        other = _asserted_of_others(typed, option_text) & answer.negated & option.positive
        agreed |= other
        if other:  # and the rest of what it denies is the scope of that one negation
            against -= answer.negated
    if against & answer.negated:  # 'doesn't move' for the still side of a contrast
        from palace.review.choice_polarity import agreed as contrast_agreed

        sides = contrast_agreed(typed, option_text)
        agreed |= sides
        against -= sides
    if _PURPOSE.match(clean(typed)) and _COUNTERFACTUAL.search(option_text.casefold()):
        # 'so that a lucky early game is not kept' is the reason 'a lucky episode would be
        # kept' gives: what the answer's purpose rules out is what the option says would be
        agreed |= answer.negated & option.positive
        against -= answer.negated & option.positive
    return frozenset(against), agreed


def option_by_meaning(typed: str, options: Sequence[str]) -> int | None:
    """The index of the one option the answer's own words clearly name, else None."""
    best = _best_by_words(typed, options)
    return None if best is None or crossed(typed, options[best]) else best


def swapped_option(typed: str, options: Sequence[str]) -> int | None:
    """The option whose words the answer says paired the other way round ('an EWMA looks
    forward, the discount backward' for 'an EWMA weighs past values; γ weighs future
    rewards'): a different claim from that option's, so the answer is wrong; else None."""
    best = _best_by_words(typed, options)
    return best if best is not None and crossed(typed, options[best]) else None


def _best_by_words(typed: str, options: Sequence[str]) -> int | None:
    """The option the answer's words weigh most for, by the rules above (pairing aside)."""
    answer = words(typed)
    evidence = answer.positive - {"not"}
    if not (evidence or answer.negated) or len(options) < 2:
        return None
    if _BARE_CONTRAST.match(clean(typed)):
        return None  # 'past vs future' names both sides, not which is which: ask again
    own = [words(option) for option in options]
    n = len(options)
    # words no option has are the learner's own elaboration ('the reward the agent earns'):
    # no evidence for or against any option, so coverage counts only the words options use
    known = evidence & frozenset().union(*(option.all for option in own))

    def weight(token: str) -> float:
        df = sum(token in option.all for option in own)
        return 0.0 if df == 0 else (n - df) / (n - 1)

    scores, covered, unique = [], [], []
    for text, option in zip(options, own, strict=True):
        # a word the answer rules out that the option rules out too is agreement ('no motion
        # information' and 'not which way or how fast it moves')
        hits = [t for t in evidence if t in option.all] + [
            t for t in answer.negated if t in option.negated]
        against, agreed = _against(typed, text)
        hits += sorted(agreed)
        # rounded: a sum over a set must not depend on the set's (hash-seeded) order
        scores.append(round(sum(weight(t) for t in hits) -
                            sum(max(weight(t), 0.5) for t in against), 6))
        covered.append(min(len(hits) / max(len(known), 1), 1.0))
        unique.append(sum(1 for t in hits if weight(t) == 1.0 and t not in against))
    best = max(range(n), key=scores.__getitem__)
    rest = max(score for i, score in enumerate(scores) if i != best)
    rivals = max((unique[i] for i in range(n) if i != best), default=0)
    # a clear margin; a smaller one where only the best option has words of its own
    margin = 0.25 if unique[best] and not rivals else 0.5
    # a weaker best is enough when no other option has any evidence at all
    floor = 1.0 if rest > 0 else 0.6
    if scores[best] < floor or scores[best] - rest < margin or covered[best] < 0.5:
        return None
    if rivals and rivals >= unique[best] and scores[best] < 2 * rest:
        return None  # as many words only another option has, and no clear lead: ask again
    return best


_PARTS = re.compile(r"[;,.]|\b(?:but|while|whereas|and)\b", re.IGNORECASE)


def crossed(typed: str, option: str) -> bool:
    """Whether the answer pairs the words of the option's clauses the other way round: two of
    its clauses each mix words that only one clause of the option has with words that only
    another has, the same two clauses ('EWMA … future', 'γ … past' for 'an EWMA weighs past
    values; γ weighs future rewards'). Words are a bag; this is what keeps their pairing. (A
    clause that joins two of the option's, 'decorrelation', and one that joins two others is
    a summary, not a swap.)"""
    clauses = [words(part).all - {"not"} for part in _PARTS.split(option) if part.strip()]
    if len(clauses) < 2:
        return False
    only = [c - frozenset().union(*(o for j, o in enumerate(clauses) if j != i))
            for i, c in enumerate(clauses)]
    spans = []
    for part in _PARTS.split(clean(typed)):
        said = words(part).all if part.strip() else frozenset()
        span = frozenset(i for i, mine in enumerate(only) if said & mine)
        if len(span) >= 2:
            spans.append(span)
    return len(spans) > len(set(spans))
